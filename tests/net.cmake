# Tests for the net module (registered with throng_test, see CMakeLists.txt).
