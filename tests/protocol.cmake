# Tests for the protocol module (registered with throng_test, see CMakeLists.txt).
throng_test(throng_protocol_unit_tests LABEL unit
  SOURCES unit/protocol_messages_test.cpp unit/protocol_crypto_test.cpp
          unit/protocol_sequence_test.cpp unit/protocol_snapshot_test.cpp
  LIBS throng::protocol)

if(THRONG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(throng-bench-protocol bench/bench_protocol.cpp)
  target_link_libraries(throng-bench-protocol PRIVATE throng::protocol throng::sim throng::scene
                                                      benchmark::benchmark)
  target_compile_definitions(throng-bench-protocol PRIVATE
                             THRONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  throng_target_defaults(throng-bench-protocol)
endif()
