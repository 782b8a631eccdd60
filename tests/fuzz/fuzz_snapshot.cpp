// libFuzzer target: snapshot parts off the network. decode_part with and without the baseline
// must return a value or a Drop, never crash or hang; a part that decodes must re-encode to
// parts that decode to the encoder's own reconstruction (EncodedSnapshot::view), with the same
// agents (headings aside, see below); assemble must refuse a duplicated part.

#include <cstdlib>

#include "fuzz_common.hpp"

using namespace throng;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const protocol::View baseline = fuzz::fuzz_baseline();
  const std::span<const uint8_t> part(data, size);
  (void)protocol::parse_part_header(part);
  for (const protocol::View* base : {static_cast<const protocol::View*>(nullptr), &baseline}) {
    auto d = protocol::decode_part(fuzz::kQuant, base, part);
    if (!d) continue;
    // Whatever decoded must be a valid target: sorted, in range, and encodable back.
    protocol::View v;
    v.tick = d->header.tick;
    v.agents = d->agents;
    for (size_t i = 0; i < v.agents.size(); ++i) {
      if (v.agents[i].id < d->header.id_lo || v.agents[i].id > d->header.id_hi) std::abort();
      if (i > 0 && v.agents[i - 1].id >= v.agents[i].id) std::abort();
    }
    const bool full = d->header.baseline_tick == protocol::kNoTick;
    protocol::View b = baseline;
    b.tick = d->header.baseline_tick;
    const auto enc = protocol::encode_snapshot(fuzz::kQuant, full ? nullptr : &b, v, 0);
    std::vector<protocol::DecodedPart> parts;
    for (const auto& p : enc.parts) {
      auto again = protocol::decode_part(fuzz::kQuant, full ? nullptr : &b, p);
      if (!again) std::abort();
      parts.push_back(std::move(*again));
    }
    auto whole = protocol::assemble(parts);
    if (!whole || whole->agents != enc.view->agents) std::abort();
    // Agents outside this part's range come from the baseline in the re-encoding; compare
    // only the range. Positions, ids and attributes come back exactly, and velocities too
    // (kept agents' are derived from the same positions and baseline); a heading may not: the
    // encoder picks the derived heading where the decoded one was merely close to it.
    std::vector<protocol::AgentState> in;
    for (auto a : whole->agents) {
      if (a.id >= d->header.id_lo && a.id <= d->header.id_hi) in.push_back(a);
    }
    if (in.size() != d->agents.size()) std::abort();
    for (size_t i = 0; i < in.size(); ++i) {
      protocol::AgentState a = in[i];
      a.heading = d->agents[i].heading;
      if (a != d->agents[i]) std::abort();
    }
    std::vector<protocol::DecodedPart> dup = {*d, *d};
    if (d->header.count != 2 && protocol::assemble(dup)) std::abort();
  }
  return 0;
}
