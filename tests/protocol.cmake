# Tests for the protocol module (registered with throng_test, see CMakeLists.txt).
throng_test(throng_protocol_unit_tests LABEL unit
  SOURCES unit/protocol_messages_test.cpp unit/protocol_crypto_test.cpp
          unit/protocol_sequence_test.cpp unit/protocol_snapshot_test.cpp
  LIBS throng::protocol)
