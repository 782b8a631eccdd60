// libFuzzer target: the TCP control stream. The parser is fed the input in chunks whose sizes
// come from the input itself; every frame must parse to a message or a Drop, and a message that
// decodes must encode and decode again.

#include <cstdlib>

#include "throng/protocol/control.hpp"

using namespace throng::protocol;

namespace {
void check_round_trip(const ControlMessage& m) {
  const auto frame = encode_frame(m);
  if (frame.size() < 5) std::abort();
  if (!decode_message(std::span(frame).subspan(4))) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> in(data, size);
  if (auto m = decode_message(in)) check_round_trip(*m);
  FrameParser p(4096);
  size_t pos = 0;
  while (pos < in.size()) {
    const size_t chunk = std::min<size_t>(in.size() - pos, 1 + in[pos] % 64);
    p.feed(in.subspan(pos, chunk));
    pos += chunk;
    while (auto r = p.next()) {
      if (r->has_value()) check_round_trip(**r);
    }
    if (p.broken() && p.next().has_value()) std::abort();
  }
  return 0;
}
