# Tests for the protocol module (registered with throng_test, see CMakeLists.txt).
