// Snapshot encoder (SPEC.md §5.5, §5.8): walks the union of baseline and target ids in order and
// codes each item (add, removed, kept) into the current part; a part is closed before the item
// that would make it overflow (the item is coded, found too big, rolled back, and coded again
// at the start of a fresh part). What each item decodes as does not depend on the part it lands
// in, so the reconstructed target (EncodedSnapshot::view) is built alongside.

#include <algorithm>

#include "snapshot_agent.hpp"
#include "snapshot_header.hpp"

namespace throng::protocol {

namespace {

constexpr size_t kMaxParts = 255;

class PartWriter {
public:
  PartWriter(const WireLimits& l, const Motion& mo, size_t max_body)
      : l_(l), mo_(mo), max_body_(max_body) {}

  // Codes one item; false (and nothing coded) if it does not fit this part any more.
  // `base` null: an add; `target` null: a removal. For a kept agent, `target` is the state
  // decoders will reconstruct (kept_state or, held, the baseline's).
  bool code(const AgentState* base, const AgentState* target, bool held, uint32_t last_id,
            bool force) {
    if (!force && items_ >= kMaxItemsPerPart) return false;
    const auto mark = enc_.mark();
    const PartContext saved = ctx_;
    EncodeSide side{enc_};
    if (base == nullptr) {
      side.bit(m_.add_follows[ctx_.prev_add ? 1 : 0], true);
      AgentState t = *target;
      code_add(side, m_, ctx_, l_, next_id_, last_id, t);
    } else {
      side.bit(m_.add_follows[ctx_.prev_add ? 1 : 0], false);
      side.bit(m_.removed, target == nullptr);
      if (target == nullptr) {
        ctx_.prev_add = false;
      } else {
        AgentState t = *target;
        code_kept(side, m_, ctx_, l_, mo_, *base, t, held);
      }
    }
    // The end-of-part bit still has to fit.
    if (!force &&
        enc_.size_if_finished_after_zero(m_.add_follows[ctx_.prev_add ? 1 : 0]) > max_body_) {
      enc_.rollback(mark);
      ctx_ = saved;
      return false;
    }
    next_id_ = (base ? base->id : target->id) + 1;  // ids < kNoAgent, so no wrap
    ++items_;
    return true;
  }

  [[nodiscard]] size_t items() const { return items_; }

  std::vector<uint8_t> finish() {
    enc_.bit(m_.add_follows[ctx_.prev_add ? 1 : 0], 0);  // no more adds, no baseline agent left
    return enc_.finish();
  }

  void start(uint32_t id_lo) { next_id_ = id_lo; }

private:
  const WireLimits& l_;
  const Motion& mo_;
  size_t max_body_;
  rc::Encoder enc_;
  PartModels m_;
  PartContext ctx_;
  uint32_t next_id_ = 0;
  size_t items_ = 0;
};

}  // namespace

EncodedSnapshot encode_snapshot(const Quantization& q, const View* baseline, const View& target,
                                uint64_t tick_time_us, const EncodeOptions& options) {
  const WireLimits l(q);
  // A baseline at tick kNoTick cannot be named in a part header: such a snapshot goes full.
  if (baseline != nullptr && baseline->tick == kNoTick) baseline = nullptr;
  EncodedSnapshot out;
  out.tick = target.tick;
  out.baseline_tick = baseline ? baseline->tick : kNoTick;
  out.agents = target.agents.size();
  const Motion mo(baseline ? target.tick - baseline->tick : 0, q.tick_rate);
  const size_t max_body =
      options.max_part_bytes > kPartHeaderBytes ? options.max_part_bytes - kPartHeaderBytes : 0;

  struct Pending {
    std::vector<uint8_t> body;
    uint32_t id_lo, id_hi;
  };
  std::vector<Pending> parts;
  auto writer = std::make_unique<PartWriter>(l, mo, max_body);
  uint32_t id_lo = 0;
  writer->start(id_lo);
  auto view = std::make_shared<View>();
  view->tick = target.tick;

  static const std::vector<AgentState> kEmpty;
  const auto& base = baseline ? baseline->agents : kEmpty;
  const auto& tgt = target.agents;
  // kNoAgent is no wire id (it would sort last): such entries are left out.
  const auto usable = [](const std::vector<AgentState>& v) {
    size_t n = v.size();
    while (n > 0 && v[n - 1].id == kNoAgent) --n;
    return n;
  };
  const size_t bn = usable(base), tn = usable(tgt);
  view->agents.reserve(tn);
  size_t bi = 0, ti = 0;
  while (bi < bn || ti < tn) {
    const AgentState* b = nullptr;
    const AgentState* t = nullptr;
    AgentState lb, lt;
    uint32_t id = 0;
    bool held = false;
    if (ti >= tn || (bi < bn && base[bi].id < tgt[ti].id)) {
      lb = legal(base[bi++], l);
      b = &lb;
      id = lb.id;
    } else if (bi >= bn || tgt[ti].id < base[bi].id) {
      lt = legal(tgt[ti++], l);
      t = &lt;
      id = lt.id;
    } else {
      lb = legal(base[bi++], l);
      lt = legal(tgt[ti++], l);
      b = &lb;
      t = &lt;
      id = lb.id;
      // Held: the target was given the baseline's state (an agent the server did not update),
      // or coding it would reconstruct exactly that (an agent at rest).
      held = lt == lb;
      if (!held) {
        lt = kept_state(mo, lb, lt, options.heading_tolerance);
        held = lt == lb;
      }
      if (held) lt = lb;
    }
    // An add may take any id up to the next baseline agent (or the end of the id space).
    const uint32_t last_id = bi < bn ? base[bi].id - 1 : kNoAgent - 1;
    const uint32_t item_id = b ? id : last_id;
    // The last part allowed takes what is left, even past max_part_bytes (see SPEC.md §5.5).
    const bool last_part = parts.size() + 1 >= kMaxParts;
    if (!writer->code(b, t, held, item_id, last_part)) {
      if (writer->items() == 0) {
        writer->code(b, t, held, item_id, true);  // too big even alone: send it anyway
      } else {
        parts.push_back({writer->finish(), id_lo, id - 1});
        id_lo = id;
        writer = std::make_unique<PartWriter>(l, mo, max_body);
        writer->start(id_lo);
        if (!writer->code(b, t, held, item_id, false)) writer->code(b, t, held, item_id, true);
      }
    }
    if (t != nullptr) view->agents.push_back(lt);
  }
  parts.push_back({writer->finish(), id_lo, kNoAgent});
  out.view = std::move(view);

  PartHeader h;
  h.tick = out.tick;
  h.baseline_tick = out.baseline_tick;
  h.tick_time_us = tick_time_us;
  h.count = static_cast<uint8_t>(parts.size());
  out.parts.reserve(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    h.index = static_cast<uint8_t>(i);
    h.id_lo = parts[i].id_lo;
    h.id_hi = parts[i].id_hi;
    std::vector<uint8_t> bytes;
    bytes.reserve(kPartHeaderBytes + parts[i].body.size());
    write_part_header(bytes, h);
    bytes.insert(bytes.end(), parts[i].body.begin(), parts[i].body.end());
    out.payload_bits += parts[i].body.size() * 8;
    out.parts.push_back(std::move(bytes));
  }
  return out;
}

}  // namespace throng::protocol
