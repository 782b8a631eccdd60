# Part "synth" of the vision tests: the synthetic camera's options, determinism, ground truth
# against its own masks and camera, perspective lean, illumination events, end of stream; the
# head points of the exported training data.
throng_test(throng_vision_synth_tests LABEL unit
  SOURCES unit/vision_synth_options_test.cpp unit/vision_synth_source_test.cpp
          unit/vision_synthetic_export_test.cpp
  LIBS throng::vision)

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(throng-bench-vision-synth bench/bench_vision_synth.cpp)
  target_link_libraries(throng-bench-vision-synth PRIVATE throng::vision benchmark::benchmark)
  throng_target_defaults(throng-bench-vision-synth)
endif()
