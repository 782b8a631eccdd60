# Tests for server/ops (metric registry, Prometheus text, the Beast HTTP server) and the
# server's metric families (server/app/metrics_runtime.*). HTTP tests run on 127.0.0.1 with
# ephemeral ports and short timeouts.
throng_test(throng_ops_unit_tests LABEL unit
  SOURCES unit/ops_metrics_test.cpp
  LIBS throng::ops)
throng_test(throng_ops_tests LABEL integration
  SOURCES integration/ops_http_test.cpp integration/ops_server_metrics_test.cpp
  LIBS throng_server_app)
# GCC 12 with the sanitizers reports -Wmaybe-uninitialized inside Beast's response parser
# (a boost::optional in basic_parser.hpp), a known false positive in the clients' code here.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(throng_ops_tests PRIVATE -Wno-maybe-uninitialized)
endif()
