# The tools that make content: the head detector's trainer (issue "Vision II").
add_executable(throng-train-detector tools/train_detector.cpp)
target_link_libraries(throng-train-detector PRIVATE throng::vision CLI11::CLI11 spdlog::spdlog
                                                    nlohmann_json::nlohmann_json)
throng_target_defaults(throng-train-detector)

# Synthetic camera frames with their head points: training data for a CNN head detector.
add_executable(throng-export-synthetic tools/export_synthetic.cpp)
target_link_libraries(throng-export-synthetic PRIVATE throng::vision CLI11::CLI11 spdlog::spdlog)
throng_target_defaults(throng-export-synthetic)
