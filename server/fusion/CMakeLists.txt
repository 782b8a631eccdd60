# throng_fusion: camera tracks -> Tracked agents and ghosts (docs/fusion.md). Depends on the
# simulator only: no OpenCV, no network, so the server, replay and tests share it.
add_library(throng_fusion
  src/fusion.cpp
)
add_library(throng::fusion ALIAS throng_fusion)
target_include_directories(throng_fusion PUBLIC include PRIVATE src)
target_link_libraries(throng_fusion PUBLIC throng::sim)
throng_target_defaults(throng_fusion)
throng_deterministic_fp(throng_fusion)
