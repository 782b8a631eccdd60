// Snapshot part decoder (SPEC.md §5.8, §5.10). Bytes off the network: every loop is bounded
// (by the baseline agents in the part's range and kMaxItemsPerPart adds), every value is
// range-checked, and the part must end exactly where the range coder's flush ends.

#include <algorithm>

#include "snapshot_agent.hpp"
#include "snapshot_header.hpp"

namespace throng::protocol {

Expected<DecodedPart> decode_part(const Quantization& q, const View* baseline,
                                  std::span<const uint8_t> part) {
  auto header = parse_part_header(part);
  if (!header) return header.error();
  const PartHeader& h = *header;
  if (!q.valid()) return Drop::BadValue;
  const bool full = h.baseline_tick == kNoTick;
  if (!full && (baseline == nullptr || baseline->tick != h.baseline_tick)) return Drop::NoBaseline;
  static const std::vector<AgentState> kEmpty;
  const std::vector<AgentState>& base = full ? kEmpty : baseline->agents;
  const Motion mo(full ? 0 : h.tick - h.baseline_tick, q.tick_rate);
  const WireLimits l(q);

  auto bi = std::lower_bound(base.begin(), base.end(), h.id_lo,
                             [](const AgentState& a, uint32_t id) { return a.id < id; });
  rc::Decoder dec(part.subspan(kPartHeaderBytes));
  DecodeSide side{dec};
  PartModels m;
  PartContext ctx;
  DecodedPart out;
  out.header = h;
  // Room for the baseline agents in range (most are kept); adds grow it.
  const auto be = std::upper_bound(bi, base.end(), h.id_hi,
                                   [](uint32_t id, const AgentState& a) { return id < a.id; });
  out.agents.reserve(static_cast<size_t>(be - bi));
  uint64_t next_id = h.id_lo;  // smallest id the next add may have
  for (size_t items = 0;; ++items) {
    const bool has_base = bi != base.end() && bi->id <= h.id_hi;
    const bool add = side.bit(m.add_follows[ctx.prev_add ? 1 : 0], false) != 0;
    if (!add && !has_base) break;  // end of part
    if (items >= kMaxItemsPerPart) return Drop::BadValue;
    if (add) {
      // kNoAgent is no wire id: an add never takes it.
      const uint64_t last_id =
          has_base ? uint64_t{bi->id} - 1 : std::min<uint64_t>(h.id_hi, kNoAgent - 1);
      if (next_id > last_id) return Drop::BadValue;  // no id left for it
      AgentState t;
      code_add(side, m, ctx, l, static_cast<uint32_t>(next_id), static_cast<uint32_t>(last_id), t);
      if (side.bad) break;
      out.agents.push_back(t);
      next_id = uint64_t{t.id} + 1;
    } else {
      const AgentState b = legal(*bi++, l);  // as the encoder saw it
      next_id = uint64_t{b.id} + 1;
      if (side.bit(m.removed, false) != 0) {
        ctx.prev_add = false;
      } else {
        AgentState t;
        code_kept(side, m, ctx, l, mo, b, t, false);
        if (side.bad) break;
        out.agents.push_back(t);
      }
    }
    if (dec.overrun()) return Drop::Truncated;
  }
  if (dec.overrun()) return Drop::Truncated;
  if (side.bad || !dec.ended_cleanly()) return Drop::BadValue;
  return out;
}

}  // namespace throng::protocol
