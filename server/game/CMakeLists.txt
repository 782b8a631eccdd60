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

# throng_director: the show on the simulation thread (director.hpp): players' and operators'
# commands, fusion, teams, the mode's rules and the world's step; and the trajectory CSV.
add_library(throng_director
  src/director.cpp
  src/remote_players.cpp
  src/trajectories.cpp
)
add_library(throng::director ALIAS throng_director)
target_include_directories(throng_director PUBLIC include)
target_link_libraries(throng_director PUBLIC throng::game throng::fusion throng::net throng::scene
                                             throng::protocol spdlog::spdlog)
throng_target_defaults(throng_director)
