# Tests of throng-client (client/app): snapshots, live server, bad servers.

# The pure parts: options, frame building, HUD counters, frame pacing, camera control.
throng_test(throng_client_app_unit_tests LABEL unit
  SOURCES unit/client_app_options_test.cpp unit/client_app_frame_test.cpp
          unit/client_app_hud_test.cpp unit/client_app_pacer_test.cpp
          unit/client_app_camera_test.cpp
  LIBS throng_client_app)

# The executable: a saved snapshot rendered headless (pixels at the agents), against an
# in-process server on loopback (PNG, video, saved state = the server's), and bad servers
# (garbage on the control channel, a server that goes away and comes back); the window with no
# display and under xvfb-run.
throng_test(throng_client_app_tests LABEL integration
  SOURCES integration/client_app_snapshot_test.cpp integration/client_app_live_test.cpp
          integration/client_app_bad_server_test.cpp integration/client_app_window_test.cpp
  LIBS throng::render throng::client_net throng::net throng::director throng::sim
       opencv_core opencv_imgcodecs opencv_videoio)
target_compile_definitions(throng_client_app_tests PRIVATE
  THRONG_CLIENT_EXE="$<TARGET_FILE:throng-client>")
add_dependencies(throng_client_app_tests throng-client)
