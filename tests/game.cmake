# Tests for server/game (teams of leaders, game modes). Scenes are built in code
# (tests/support/scene_builder.hpp, tests/unit/game_support.hpp); each test steps a small
# single-threaded world for a few simulated seconds, well under a second of wall time.
throng_test(throng_game_unit_tests LABEL unit
  SOURCES unit/game_teams_test.cpp unit/game_modes_test.cpp
  LIBS throng::game)
throng_test(throng_game_scenario_tests LABEL scenario
  SOURCES scenario/game_formation_test.cpp scenario/game_herding_test.cpp
          scenario/game_installation_test.cpp scenario/game_evacuation_test.cpp
  LIBS throng::game)
