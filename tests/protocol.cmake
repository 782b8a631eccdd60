# Tests for the protocol module (registered with throng_test, see CMakeLists.txt).
throng_test(throng_protocol_unit_tests LABEL unit
  SOURCES unit/protocol_messages_test.cpp unit/protocol_crypto_test.cpp
          unit/protocol_sequence_test.cpp unit/protocol_snapshot_test.cpp
          unit/protocol_vectors_test.cpp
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

# libFuzzer targets (tests/fuzz/smoke.sh builds and runs them). Clang only.
option(THRONG_FUZZ "libFuzzer targets (clang)" OFF)
if(THRONG_FUZZ)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    foreach(name fuzz_snapshot fuzz_frames fuzz_packets)
      add_executable(${name} fuzz/${name}.cpp)
      target_link_libraries(${name} PRIVATE throng::protocol)
      target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                                             -fno-omit-frame-pointer)
      target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    endforeach()
    add_custom_target(throng_fuzz DEPENDS fuzz_snapshot fuzz_frames fuzz_packets)
    # Regenerates the seed corpora: throng-fuzz-corpus tests/fuzz/corpus
    add_executable(throng-fuzz-corpus fuzz/make_corpus.cpp)
    target_link_libraries(throng-fuzz-corpus PRIVATE throng::protocol)
    target_link_options(throng-fuzz-corpus PRIVATE -fsanitize=address,undefined)
  else()
    message(WARNING "THRONG_FUZZ needs clang (libFuzzer); the fuzz targets are not built")
  endif()
endif()
