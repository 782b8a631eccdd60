# throng_render: the renderer (OpenGL 3.3 core), headless EGL and GLFW window contexts,
# camera maths, snapshot files and PNG output. GL entry points come straight from glvnd's
# libOpenGL (GL_GLEXT_PROTOTYPES, no loader): it dispatches to the context EGL or GLX made.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)  # core only: layout and font atlas

add_library(throng_render
  src/camera.cpp          # View2D maths (no GL)
  src/snapshot_file.cpp   # JSON snapshot files (no GL)
  src/image.cpp           # PNG (stb_image_write)
  src/gl_util.cpp         # shader compile/link, buffers
  src/agent_pass.cpp      # every agent in one instanced draw
  src/shape_pass.cpp      # floor plan and trails as coloured triangles
  src/trails.cpp          # trail history by agent id (no GL)
  src/floor_geometry.cpp  # floor plan -> triangles (no GL)
  src/hud_pass.cpp        # ImGui HUD, zone names, overlay, drawn by our own GL 3.3 code
  src/renderer.cpp        # the passes in order
  src/headless.cpp        # EGL surfaceless + offscreen MSAA framebuffer
  src/window.cpp          # GLFW window and input
)
add_library(throng::render ALIAS throng_render)
target_include_directories(throng_render PUBLIC include PRIVATE src)
target_link_libraries(throng_render
  PRIVATE OpenGL::OpenGL OpenGL::EGL PkgConfig::GLFW3 PkgConfig::IMGUI
          nlohmann_json::nlohmann_json)
throng_target_defaults(throng_render)
