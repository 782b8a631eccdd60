# throng_ops: what an operator's tools read from a running server. A metric registry rendered
# in the Prometheus text format (metrics.hpp) and a small Boost.Beast HTTP/1.1 server on its
# own thread (http_server.hpp). Neither knows the simulator: the server executable feeds plain
# values in (server/app/metrics_runtime.*).
add_library(throng_ops
  src/http_server.cpp
  src/metrics.cpp
)
add_library(throng::ops ALIAS throng_ops)
target_include_directories(throng_ops PUBLIC include PRIVATE src)
# Beast and Asio are header-only; Boost.System is too since 1.69. sim: Status/Result only.
target_link_libraries(throng_ops PUBLIC throng::sim Boost::headers Threads::Threads
                                 PRIVATE spdlog::spdlog)
throng_target_defaults(throng_ops)
