# Part "track": calibration (image <-> floor), assignment (Hungarian), the floor tracker
# (pyramidal Lucas-Kanade + constant-velocity Kalman), and the throng-calibrate tool.
target_sources(throng_vision PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/../src/calibration.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/hungarian.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/tracker.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/size_model.cpp)

# throng-calibrate: camera files from point correspondences (typed or clicked) or from footage.
add_executable(throng-calibrate ${CMAKE_CURRENT_LIST_DIR}/../tools/calibrate_main.cpp)
target_link_libraries(throng-calibrate PRIVATE throng::vision CLI11::CLI11 spdlog::spdlog
                                               nlohmann_json::nlohmann_json)
throng_target_defaults(throng-calibrate)
