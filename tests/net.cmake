# Tests for the net module (registered with throng_test, see CMakeLists.txt): the server
# against a raw client made of BSD sockets and the protocol library (security, snapshots,
# the encoding cache, budgets) and the WorldBridge. All on 127.0.0.1, ephemeral ports.
throng_test(throng_net_tests LABEL integration
  SOURCES integration/net_server_security_test.cpp integration/net_server_test.cpp
          integration/net_server_vision_test.cpp
  LIBS throng::net throng::protocol throng::sim)
# interest.hpp is private to the library; the tests check it directly.
target_include_directories(throng_net_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/net/src)

# The throng-vision executable: exit codes, and a synthetic camera feeding a server on loopback.
throng_test(throng_vision_cli_tests LABEL integration
  SOURCES integration/vision_cli_test.cpp
  LIBS throng::net throng::protocol throng::sim)
target_compile_definitions(throng_vision_cli_tests PRIVATE
  THRONG_VISION_EXE="$<TARGET_FILE:throng-vision>")
add_dependencies(throng_vision_cli_tests throng-vision)

# The director against a live server: players, operators and their refusals.
throng_test(throng_director_net_tests LABEL integration
  SOURCES integration/director_net_test.cpp
  LIBS throng::director throng::net throng::protocol throng::sim)
