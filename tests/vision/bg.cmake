# Part "bg" of server/vision: codebook background model and blobs (evaluated in tests/ scope).
throng_test(throng_vision_bg_tests LABEL unit
  SOURCES unit/vision_bg_codebook_test.cpp unit/vision_bg_blobs_test.cpp
          unit/vision_shadows_test.cpp unit/vision_bg_training_test.cpp
  LIBS throng::vision)

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(throng-bench-vision-bg bench/bench_vision_bg.cpp)
  target_link_libraries(throng-bench-vision-bg PRIVATE throng::vision benchmark::benchmark)
  throng_target_defaults(throng-bench-vision-bg)
endif()
