# End-to-end tests of the show (issue 6): the recording format on its own, then the real
# throng-server and throng-vision executables as processes — record and replay, trajectories,
# a remote camera over loopback, camera failure and recovery seen through /metrics.
# Every child process runs in a per-test temp dir, on 127.0.0.1 and ephemeral ports, under a
# deadline after which it is killed.
throng_test(throng_record_unit_tests LABEL unit
  SOURCES unit/record_test.cpp
  LIBS throng::record)

throng_test(throng_server_replay_tests LABEL integration
  SOURCES integration/server_replay_test.cpp
  LIBS throng::record throng::net throng::protocol throng::scene throng::sim)
target_compile_definitions(throng_server_replay_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>")
add_dependencies(throng_server_replay_tests throng-server)

throng_test(throng_server_fusion_e2e_tests LABEL integration
  SOURCES integration/server_fusion_e2e_test.cpp
  LIBS throng::sim)
target_compile_definitions(throng_server_fusion_e2e_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>"
  THRONG_VISION_EXE="$<TARGET_FILE:throng-vision>")
add_dependencies(throng_server_fusion_e2e_tests throng-server throng-vision)

# throng-operator against throng-server (and throng-vision): a remote camera relearns its
# background by name; exit codes for done, refused, not admitted, no server, no answer.
throng_test(throng_operator_cli_tests LABEL integration
  SOURCES integration/operator_cli_test.cpp
  LIBS throng::net throng::protocol throng::sim)
target_compile_definitions(throng_operator_cli_tests PRIVATE
  THRONG_SERVER_EXE="$<TARGET_FILE:throng-server>"
  THRONG_VISION_EXE="$<TARGET_FILE:throng-vision>"
  THRONG_OPERATOR_EXE="$<TARGET_FILE:throng-operator>")
add_dependencies(throng_operator_cli_tests throng-server throng-vision throng-operator)
