# Tests of throng-server's own parts (server/app), compiled in: remote cameras' track sets.
throng_test(throng_app_unit_tests LABEL unit
  SOURCES unit/app_remote_tracks_test.cpp ${PROJECT_SOURCE_DIR}/server/app/vision_runtime.cpp
  LIBS throng::vision throng::fusion throng::protocol throng::paths spdlog::spdlog CLI11::CLI11)
target_include_directories(throng_app_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/app)
