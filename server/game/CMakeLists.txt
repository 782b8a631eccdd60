# throng_game: what the show does with the crowd. Leaders (tracked people, remote players) get
# teams of virtual teammates (teams.hpp); a game mode (installation, herding, evacuation) steps
# its rules once per tick (modes.hpp). Plain C++ on top of the simulator's public API only.
add_library(throng_game
  src/agent_grid.cpp
  src/evacuation.cpp
  src/geometry.cpp
  src/herding.cpp
  src/installation.cpp
  src/modes.cpp
  src/teams.cpp
)
add_library(throng::game ALIAS throng_game)
target_include_directories(throng_game PUBLIC include PRIVATE src)
target_link_libraries(throng_game PUBLIC throng::sim)
throng_target_defaults(throng_game)
throng_deterministic_fp(throng_game)
