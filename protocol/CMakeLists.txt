# throng_protocol: the wire format shared by server and clients (protocol/SPEC.md). No OpenCV,
# no Asio: bytes in, values or drop reasons out. libsodium for tokens, MACs and AEAD.
add_library(throng_protocol
  src/bytes.cpp
  src/expected.cpp
  src/crypto.cpp
  src/sequence.cpp
  src/control.cpp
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
