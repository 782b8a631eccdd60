# Part "synth": the synthetic camera (synthetic:... URIs), a top-down renderer of people on a
# textured floor with its own ground truth, true masks and true camera. The ray-casting and
# gain/noise loops want -O3 (vectorised noise pass); no result depends on errno or traps.
set(throng_synth_sources
  ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_options.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_render.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_floor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_world.cpp)
target_sources(throng_vision PRIVATE ${throng_synth_sources})
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_render.cpp
                            ${CMAKE_CURRENT_LIST_DIR}/../src/synthetic_floor.cpp
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")
