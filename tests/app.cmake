# Tests of throng-server's own parts (server/app), compiled in: remote cameras' track sets.
throng_test(throng_app_unit_tests LABEL unit
  SOURCES unit/app_remote_tracks_test.cpp ${PROJECT_SOURCE_DIR}/server/app/vision_runtime.cpp
  LIBS throng::vision throng::fusion throng::protocol throng::paths throng::scene spdlog::spdlog
       CLI11::CLI11)
target_include_directories(throng_app_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/app)

# The cameras' operator command (relearn-background) as throng-server answers it: a real server
# on loopback with an operator and raw vision processes, and a local synthetic camera.
throng_test(throng_app_camera_tests LABEL integration
  SOURCES integration/app_camera_commands_test.cpp ${PROJECT_SOURCE_DIR}/server/app/camera_commands.cpp
          ${PROJECT_SOURCE_DIR}/server/app/vision_runtime.cpp
  LIBS throng::net throng::vision throng::fusion throng::protocol throng::paths throng::scene
       throng::sim spdlog::spdlog CLI11::CLI11)
target_include_directories(throng_app_camera_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/app)
