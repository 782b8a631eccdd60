# TUIO 1.1 and show-control OSC out (server/tuio, docs/tuio.md), received and decoded by liblo.
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
throng_test(throng_tuio_unit_tests LABEL unit
  SOURCES unit/tuio_encoder_test.cpp unit/tuio_input_test.cpp
  LIBS throng::tuio PkgConfig::LIBLO)
throng_test(throng_tuio_loopback_tests LABEL integration
  SOURCES integration/tuio_loopback_test.cpp
  LIBS throng::tuio PkgConfig::LIBLO)
throng_test(throng_tuio_server_tests LABEL integration
  SOURCES integration/tuio_server_cli_test.cpp
  LIBS PkgConfig::LIBLO nlohmann_json::nlohmann_json)
target_compile_definitions(throng_tuio_server_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
add_dependencies(throng_tuio_server_tests throng-server)
# --tuio-in: a liblo sender as an external tracker; its cursors in the world, on /metrics.
throng_test(throng_tuio_input_tests LABEL integration
  SOURCES integration/tuio_input_cli_test.cpp
  LIBS PkgConfig::LIBLO)
target_compile_definitions(throng_tuio_input_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
add_dependencies(throng_tuio_input_tests throng-server)
# throng-server's own TUIO part (tuio_runtime.cpp in the throng_server_app library): the
# scene's "tuio" section and the director's events as show control.
throng_test(throng_tuio_app_tests LABEL unit
  SOURCES unit/tuio_runtime_test.cpp
  LIBS throng_server_app PkgConfig::LIBLO)

# libFuzzer target for the strict OSC reader and the TUIO input decoder (tests/fuzz/smoke.sh).
if(THRONG_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_executable(fuzz_tuio_input fuzz/fuzz_tuio_input.cpp)
  target_link_libraries(fuzz_tuio_input PRIVATE throng::tuio)
  target_compile_options(fuzz_tuio_input PRIVATE -fsanitize=fuzzer,address,undefined
                                                 -fno-omit-frame-pointer)
  target_link_options(fuzz_tuio_input PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(throng_fuzz fuzz_tuio_input)
endif()
