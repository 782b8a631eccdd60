// libFuzzer target: TUIO input. Every datagram must be read by the strict OSC reader without
// a fault, and the decoder must either accept it or name one drop reason; what it keeps stays
// within its limits and on finite floor positions. The input is split into datagrams at
// "\n--\n" marks, so a run also exercises state across bundles (fseq, alive, sources).

#include <cmath>
#include <cstdlib>
#include <span>
#include <string_view>

#include "throng/tuio/input.hpp"
#include "throng/tuio/osc_reader.hpp"

using namespace throng::tuio;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  InputConfig config;
  config.transform = FloorTransform::rectangle(-20, -10, 40, 20, 0.3, true);
  config.max_sources = 4;
  config.max_cursors = 32;
  InputDecoder decoder(config);
  OscPacket packet;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  size_t start = 0;
  uint64_t datagrams = 0;
  double now = 0;
  while (start <= all.size()) {
    const size_t mark = std::min(all.find("\n--\n", start), all.size());
    const auto bytes = std::span(data + start, mark - start);
    const OscError e = read_packet(bytes, packet);
    if (e != OscError::None && (!packet.messages.empty() || !packet.args.empty())) std::abort();
    // The sender: one of a few, chosen by the datagram's length.
    const std::string_view sender = bytes.size() % 3 == 0   ? "a:1"
                                    : bytes.size() % 3 == 1 ? "b:2"
                                                            : "c:3";
    (void)decoder.receive(sender, bytes, now);
    ++datagrams;
    now += 0.01;
    start = mark + 4;
  }
  const InputCounters& c = decoder.counters();
  uint64_t dropped = 0;
  for (const uint64_t d : c.drops) dropped += d;
  if (c.datagrams != datagrams || c.bundles + dropped != datagrams) std::abort();
  if (decoder.sources().size() > config.max_sources) std::abort();
  for (const auto& [name, s] : decoder.sources()) {
    if (s.cursors.size() > config.max_cursors) std::abort();
    for (const FloorCursor& cur : s.cursors) {
      if (!std::isfinite(cur.x) || !std::isfinite(cur.y) || !std::isfinite(cur.vx) ||
          !std::isfinite(cur.vy)) {
        std::abort();
      }
    }
  }
  return 0;
}
