# End-to-end tests of the show (issue 6): the recording format on its own, then the real
# throng-server and throng-vision executables as processes — record and replay, trajectories,
# a remote camera over loopback, camera failure and recovery seen through /metrics.
# Every child process runs in a per-test temp dir, on 127.0.0.1 and ephemeral ports, under a
# deadline after which it is killed.
throng_test(throng_record_unit_tests LABEL unit
  SOURCES unit/record_test.cpp
  LIBS throng::record)
