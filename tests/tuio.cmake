# TUIO 1.1 and show-control OSC out (server/tuio, docs/tuio.md), received and decoded by liblo.
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
throng_test(throng_tuio_unit_tests LABEL unit
  SOURCES unit/tuio_encoder_test.cpp
  LIBS throng::tuio PkgConfig::LIBLO)
throng_test(throng_tuio_loopback_tests LABEL integration
  SOURCES integration/tuio_loopback_test.cpp
  LIBS throng::tuio PkgConfig::LIBLO)
throng_test(throng_tuio_server_tests LABEL integration
  SOURCES integration/tuio_server_cli_test.cpp
  LIBS PkgConfig::LIBLO)
target_compile_definitions(throng_tuio_server_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
add_dependencies(throng_tuio_server_tests throng-server)
