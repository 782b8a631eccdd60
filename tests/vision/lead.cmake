# Scoring and the stage: metrics, MOT files, head points, configuration, runner, evaluation
# tool, and the accuracy targets on synthetic footage (scenario).
throng_test(throng_vision_lead_tests LABEL unit
  SOURCES unit/vision_lead_metrics_test.cpp unit/vision_lead_config_test.cpp
          unit/vision_lead_runner_test.cpp unit/vision_lead_appearance_test.cpp
          unit/vision_points_test.cpp
  LIBS throng::vision)
throng_test(throng_vision_scenario_tests LABEL scenario
  SOURCES scenario/vision_synthetic_test.cpp
  LIBS throng::vision)
# Real clips of ../shared/data against content/eval's hand labels (skipped where absent).
throng_test(throng_vision_real_footage_tests LABEL scenario
  SOURCES scenario/vision_real_footage_test.cpp
  LIBS throng::vision)

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(throng-bench-vision bench/bench_vision.cpp)
  target_link_libraries(throng-bench-vision PRIVATE throng::vision benchmark::benchmark)
  throng_target_defaults(throng-bench-vision)
endif()

# throng-eval's command line and JSON, as scripts use them.
throng_test(throng_vision_eval_cli_tests LABEL integration
  SOURCES integration/vision_eval_cli_test.cpp
  LIBS throng::vision nlohmann_json::nlohmann_json)
target_compile_definitions(throng_vision_eval_cli_tests PRIVATE
  THRONG_EVAL_EXE="$<TARGET_FILE:throng-eval>")
add_dependencies(throng_vision_eval_cli_tests throng-eval)
