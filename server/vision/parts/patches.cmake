# Training patches of the head-and-shoulders detector (issue "Vision II"): people, floors,
# shadows and objects rendered with the synthetic camera's renderer, in the canonical frame.
# Same config, same bits: no fused multiply-add contraction in the photometrics.
target_sources(throng_vision PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../src/head_patches.cpp)
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/../src/head_patches.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
