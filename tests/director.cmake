# The director through Director::tick(commands, tracks) only, as throng-server drives it:
# herding with scripted players, ghosts and camera failure seen on the wire, team formation
# round a tracked person, the whole show's determinism on 1 and 2 threads, operator reset.
# Scenes are built in code; every test is a few simulated seconds, well under 3 s of wall time.
throng_test(throng_director_scenario_tests LABEL scenario
  SOURCES scenario/director_herding_test.cpp scenario/director_people_test.cpp
          scenario/director_show_test.cpp
  LIBS throng::director)
