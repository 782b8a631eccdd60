# Tests and benchmark of the renderer (client/render).

# No GL: camera maths, snapshot files, PNG files, trail history.
throng_test(throng_render_unit_tests LABEL unit
  SOURCES unit/render_camera_test.cpp unit/render_snapshot_file_test.cpp
          unit/render_image_test.cpp unit/render_trails_test.cpp
  LIBS throng::render)
target_include_directories(throng_render_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/client/render/src)

# Headless GL (EGL surfaceless, Mesa llvmpipe): pixels at known agents, aspect ratio across
# framebuffer sizes, floor plan, trails, HUD and overlay; the GLFW window where a display exists.
throng_test(throng_render_gl_tests LABEL unit
  SOURCES render/render_pixels_test.cpp render/render_aspect_test.cpp
          render/render_hud_test.cpp render/render_window_test.cpp
  LIBS throng::render)
target_include_directories(throng_render_gl_tests PRIVATE ${PROJECT_SOURCE_DIR}/client/render/src)

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  find_package(OpenGL REQUIRED COMPONENTS OpenGL)  # glFinish
  # Frames per second headless on llvmpipe, 1280x720: 1k / 10k / 100k agents, draw + glFinish,
  # and with the RGB readback.
  add_executable(throng-bench-render bench/bench_render.cpp)
  target_link_libraries(throng-bench-render PRIVATE throng::render OpenGL::OpenGL benchmark::benchmark)
  throng_target_defaults(throng-bench-render)
endif()
