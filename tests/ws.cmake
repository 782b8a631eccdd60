# WebSocket spectators (protocol/SPEC.md §11): the HTTP server's upgrade route handing
# connections to the net::Server, and a Beast client on 127.0.0.1 that decodes the stream.
throng_test(throng_ws_tests LABEL integration
  SOURCES integration/ws_spectator_test.cpp integration/ws_http_upgrade_test.cpp
          unit/ws_transport_test.cpp
  LIBS throng::net throng::ops throng::protocol throng::sim)
# The unit tests reach the transport's internal headers (origin check, frame cost).
target_include_directories(throng_ws_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/net/src)
# GCC 12 with the sanitizers reports -Wmaybe-uninitialized inside Beast's parsers (as for
# throng_ops_tests), a known false positive in the client code here.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(throng_ws_tests PRIVATE -Wno-maybe-uninitialized)
endif()

# The real executable: the page at /, /ws beside /metrics and /health.
throng_test(throng_ws_cli_tests LABEL integration
  SOURCES integration/ws_server_cli_test.cpp
  LIBS throng::protocol throng::web_assets Boost::headers)
target_compile_definitions(throng_ws_cli_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
add_dependencies(throng_ws_cli_tests throng-server)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(throng_ws_cli_tests PRIVATE -Wno-maybe-uninitialized)
endif()
