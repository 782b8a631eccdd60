# Tests for the client module (registered with throng_test, see CMakeLists.txt).
