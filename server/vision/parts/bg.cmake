# Part "bg": codebook background subtraction (Kim 2005 + the seed's auxiliary codebook) and
# foreground regions (blobs). The per-row kernels want -O3 vectorisation; no result depends on
# trapping maths or errno, so GCC may if-convert and vectorise the float compares freely.
target_sources(throng_vision PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/../src/codebook.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/codebook_gpu.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/blobs.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../src/shadows.cpp)
# The codebook's "gpu" backend: OpenGL 4.3 compute shaders on server/gpu's headless context.
target_link_libraries(throng_vision PRIVATE throng::gpu)
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/../src/codebook.cpp
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")
