// libFuzzer target: UDP datagrams. Every reader must return a value or a Drop for any bytes.

#include "fuzz_common.hpp"
#include "throng/protocol/packet.hpp"

using namespace throng;
using namespace throng::protocol;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const SessionKey key = fuzz::fuzz_key();
  const std::span<const uint8_t> d(data, size);
  (void)read_header(d);
  (void)verify_mac(key, d);
  (void)read_connect_request(d);
  (void)read_challenge_response(d);
  (void)read_client_update(d);
  (void)read_challenge(key, d);
  (void)read_snapshot_packet(d, key, false);
  (void)read_snapshot_packet(d, key, true);
  return 0;
}
