# Tests for server/ops (metric registry, Prometheus text, the Beast HTTP server) and the
# server's metric families (server/app/metrics_runtime.*). HTTP tests run on 127.0.0.1 with
# ephemeral ports and short timeouts.
throng_test(throng_ops_unit_tests LABEL unit
  SOURCES unit/ops_metrics_test.cpp
  LIBS throng::ops)
throng_test(throng_ops_tests LABEL integration
  SOURCES integration/ops_http_test.cpp integration/ops_server_metrics_test.cpp
          ${PROJECT_SOURCE_DIR}/server/app/metrics_runtime.cpp
  LIBS throng::ops throng::net spdlog::spdlog CLI11::CLI11)
# metrics_runtime.hpp reads vision::RunnerStats, a plain struct: the vision headers (and
# OpenCV's, which they include) suffice, without building the vision library.
target_include_directories(throng_ops_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/app
                           ${PROJECT_SOURCE_DIR}/server/vision/include)
target_include_directories(throng_ops_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# GCC 12 with the sanitizers reports -Wmaybe-uninitialized inside Beast's response parser
# (a boost::optional in basic_parser.hpp), a known false positive in the clients' code here.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(throng_ops_tests PRIVATE -Wno-maybe-uninitialized)
endif()
