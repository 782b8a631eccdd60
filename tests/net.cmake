# Tests for the net module (registered with throng_test, see CMakeLists.txt): the server
# against a raw client made of BSD sockets and the protocol library (security, snapshots,
# the encoding cache, budgets) and the WorldBridge. All on 127.0.0.1, ephemeral ports.
throng_test(throng_net_tests LABEL integration
  SOURCES integration/net_server_security_test.cpp integration/net_server_test.cpp
          integration/net_server_vision_test.cpp
  LIBS throng::net throng::protocol throng::sim)
# interest.hpp is private to the library; the tests check it directly.
target_include_directories(throng_net_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/net/src)
