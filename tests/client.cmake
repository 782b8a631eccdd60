# Tests for the client module (registered with throng_test, see CMakeLists.txt).

# Pure parts of the client library: interpolation, snapshot reassembly, backoff.
throng_test(throng_client_unit_tests LABEL unit
  SOURCES unit/client_interpolation_test.cpp unit/client_receiver_test.cpp
          unit/client_backoff_test.cpp
  LIBS throng::client_net)
target_include_directories(throng_client_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/client/net/src)

# Client against an in-process server (net::Server + sim::World): loopback convergence, a
# lossy relay, reconnects, and the throng-bots executable.
throng_test(throng_client_integration_tests LABEL integration
  SOURCES integration/net_loopback_test.cpp integration/net_lossy_test.cpp
          integration/net_loopback_reconnect_test.cpp integration/net_loopback_bots_test.cpp
  LIBS throng::client_net throng::net throng::director throng::sim nlohmann_json::nlohmann_json)
target_compile_definitions(throng_client_integration_tests PRIVATE
  THRONG_BOTS_EXE="$<TARGET_FILE:throng-bots>")
add_dependencies(throng_client_integration_tests throng-bots)
