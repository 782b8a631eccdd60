# Tests for server/fusion (camera tracks -> Tracked agents, ghosts, multi-camera merging).
# Scenes are built in code (tests/support/scene_builder.hpp); every test steps a small world
# for a few simulated seconds, so each runs well under a second.
throng_test(throng_fusion_unit_tests LABEL unit
  SOURCES unit/fusion_tracks_test.cpp unit/fusion_input_test.cpp
  LIBS throng::fusion)
throng_test(throng_fusion_scenario_tests LABEL scenario
  SOURCES scenario/fusion_ghost_test.cpp scenario/fusion_cameras_test.cpp
          scenario/fusion_determinism_test.cpp
  LIBS throng::fusion)
