# Tests of throng-server's own parts (the throng_server_app library): remote cameras' track sets.
throng_test(throng_app_unit_tests LABEL unit
  SOURCES unit/app_remote_tracks_test.cpp
  LIBS throng_server_app throng::protocol)

# The cameras' operator command (relearn-background) as throng-server answers it: a real server
# on loopback with an operator and raw vision processes, and a local synthetic camera.
throng_test(throng_app_camera_tests LABEL integration
  SOURCES integration/app_camera_commands_test.cpp
  LIBS throng_server_app throng::protocol)
