# Scoring: metrics, MOT files and hand-labelled head points; the pipeline, its configuration
# and the runner thread; the evaluation tool.
target_sources(throng_vision PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/../src/metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/mot_io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/head_points.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/pipeline.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/vision_config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/runner.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/evaluation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/size_from_video.cpp
)
target_link_libraries(throng_vision PRIVATE fmt::fmt)

add_executable(throng-eval ${CMAKE_CURRENT_LIST_DIR}/../tools/eval_main.cpp)
target_link_libraries(throng-eval PRIVATE throng::vision CLI11::CLI11 spdlog::spdlog)
throng_target_defaults(throng-eval)
