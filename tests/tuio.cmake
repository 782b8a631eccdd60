# TUIO 1.1 and show-control OSC out (server/tuio, docs/tuio.md), received and decoded by liblo.
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
throng_test(throng_tuio_unit_tests LABEL unit
  SOURCES unit/tuio_encoder_test.cpp
  LIBS throng::tuio PkgConfig::LIBLO)
