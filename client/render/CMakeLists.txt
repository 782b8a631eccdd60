# throng_render: the renderer (OpenGL 3.3 core), headless EGL and GLFW window contexts,
# camera, snapshot files. Filled in by the render-client issue.
add_library(throng_render INTERFACE)
add_library(throng::render ALIAS throng_render)
target_include_directories(throng_render INTERFACE include)
