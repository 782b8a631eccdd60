# throng_protocol: the wire format shared by server and clients (protocol/SPEC.md). No OpenCV,
# no Asio: bytes in, values or drop reasons out. libsodium for tokens, MACs and AEAD.
add_library(throng_protocol
  src/bytes.cpp
  src/expected.cpp
  src/crypto.cpp
  src/sequence.cpp
  src/camera_name.cpp
  src/control.cpp
  src/operator_names.cpp
  src/packet.cpp
  src/quantize.cpp
  src/snapshot.cpp
  src/snapshot_encode.cpp
  src/snapshot_decode.cpp
)
add_library(throng::protocol ALIAS throng_protocol)
target_include_directories(throng_protocol PUBLIC include PRIVATE src)
target_link_libraries(throng_protocol PRIVATE PkgConfig::SODIUM)
throng_target_defaults(throng_protocol)

# Fuzz builds (tests/fuzz/smoke.sh, build/fuzz): the library gets coverage instrumentation and
# the sanitizers so libFuzzer can steer into it.
if(THRONG_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  target_compile_options(throng_protocol PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                                 -fno-omit-frame-pointer)
endif()
