// Part headers and reassembly (SPEC.md §5.5, §5.9). The body coding is in snapshot_encode.cpp
// and snapshot_decode.cpp.

#include "throng/protocol/snapshot.hpp"

#include <algorithm>

#include "snapshot_header.hpp"

namespace throng::protocol {

size_t EncodedSnapshot::bytes() const {
  size_t n = 0;
  for (const auto& p : parts) n += p.size();
  return n;
}

Expected<PartHeader> parse_part_header(std::span<const uint8_t> part) {
  // The body is at least the 4 bytes the range decoder starts with.
  if (part.size() < kPartHeaderBytes + 4) return Drop::Truncated;
  ByteReader r(part);
  PartHeader h;
  h.tick = r.u32();
  h.baseline_tick = r.u32();
  h.tick_time_us = r.u64();
  h.index = r.u8();
  h.count = r.u8();
  h.id_lo = r.u32();
  h.id_hi = r.u32();
  if (h.count == 0 || h.index >= h.count || h.id_lo > h.id_hi) return Drop::BadValue;
  return h;
}

Expected<View> assemble(std::vector<DecodedPart> parts) {
  if (parts.empty()) return Drop::BadValue;
  std::sort(parts.begin(), parts.end(), [](const DecodedPart& a, const DecodedPart& b) {
    return a.header.index < b.header.index;
  });
  const PartHeader& first = parts.front().header;
  if (parts.size() != first.count) return Drop::BadValue;
  size_t total = 0;
  for (size_t i = 0; i < parts.size(); ++i) {
    const PartHeader& h = parts[i].header;
    if (h.index != i || h.count != first.count || h.tick != first.tick ||
        h.baseline_tick != first.baseline_tick || h.tick_time_us != first.tick_time_us) {
      return Drop::BadValue;
    }
    // The ranges must tile [0, 2^32 - 1] in index order.
    const bool starts = i == 0 ? h.id_lo == 0 : h.id_lo == parts[i - 1].header.id_hi + 1u;
    if (!starts || h.id_lo > h.id_hi || (i + 1 == parts.size() && h.id_hi != kNoAgent) ||
        (i + 1 < parts.size() && h.id_hi == kNoAgent)) {
      return Drop::BadValue;
    }
    for (const AgentState& a : parts[i].agents) {
      if (a.id < h.id_lo || a.id > h.id_hi) return Drop::BadValue;
    }
    total += parts[i].agents.size();
  }
  View v;
  v.tick = first.tick;
  v.agents.reserve(total);
  for (auto& p : parts) v.agents.insert(v.agents.end(), p.agents.begin(), p.agents.end());
  // Parts built by hand could be unsorted inside; the decoder's never are.
  for (size_t i = 1; i < v.agents.size(); ++i) {
    if (v.agents[i - 1].id >= v.agents[i].id) return Drop::BadValue;
  }
  return v;
}

}  // namespace throng::protocol
