# Tests for the client module (registered with throng_test, see CMakeLists.txt).

# Pure parts of the client library: interpolation, snapshot reassembly, backoff.
throng_test(throng_client_unit_tests LABEL unit
  SOURCES unit/client_interpolation_test.cpp unit/client_receiver_test.cpp
          unit/client_backoff_test.cpp
  LIBS throng::client_net)
target_include_directories(throng_client_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/client/net/src)
