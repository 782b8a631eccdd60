#pragma once
// The plain part header (SPEC.md §5.5): 26 bytes, little-endian.

#include <span>
#include <vector>

#include "snapshot_model.hpp"
#include "throng/protocol/bytes.hpp"

namespace throng::protocol {

inline void write_part_header(std::vector<uint8_t>& out, const PartHeader& h) {
  ByteWriter w(out);
  w.u32(h.tick);
  w.u32(h.baseline_tick);
  w.u64(h.tick_time_us);
  w.u8(h.index);
  w.u8(h.count);
  w.u32(h.id_lo);
  w.u32(h.id_hi);
}

}  // namespace throng::protocol
