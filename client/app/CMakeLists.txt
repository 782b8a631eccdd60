# throng-client: the render client (spectators, players, headless recordings); docs/client.md.
# The parts that do not need a GL context or a socket (options, frame building, HUD counters,
# frame pacing, camera control) are a library of their own, so unit tests link them.
add_library(throng_client_app STATIC
  options.cpp         # command line, HOST:PORT
  world_frame.cpp     # SceneInfo -> FloorPlan, RenderAgent -> AgentInstance, counts, input
  hud_counters.cpp    # fps, kbit/s, RTT, age, mode, scores, event lines, connection text
  camera_control.cpp  # fit / pan / zoom / follow from frame to frame
)
target_include_directories(throng_client_app PUBLIC .)
target_link_libraries(throng_client_app PUBLIC throng::client_net throng::render CLI11::CLI11)
throng_target_defaults(throng_client_app)

add_executable(throng-client
  main.cpp
  live_view.cpp        # Session on an io thread, sampled into frames; state logging
  loop_common.cpp      # one live frame, outputs, summary line
  headless_loop.cpp    # EGL at --fps for --seconds: PNG, video, snapshot
  window_loop.cpp      # GLFW window, input
  snapshot_render.cpp  # --snapshot FILE
  video_recorder.cpp   # OpenCV VideoWriter (avc1, else mp4v)
)
target_link_libraries(throng-client PRIVATE throng_client_app spdlog::spdlog
                                            opencv_core opencv_imgproc opencv_videoio)
throng_target_defaults(throng-client)
