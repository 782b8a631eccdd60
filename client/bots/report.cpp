#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "throng/protocol/expected.hpp"

namespace throng::bots {

double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return 0.0;
  // Nearest rank: the smallest value with at least p% of the samples at or below it.
  const double rank = std::ceil(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size()));
  const size_t k = rank < 1 ? 0 : static_cast<size_t>(rank) - 1;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

namespace {

double ratio(double num, double den) {
  return den > 0 ? num / den : 0.0;
}

void add_server(nlohmann::json& r, const ServerWindow& w) {
  r["server_stats_seen"] = w.latest.has_value();
  if (!w.latest) {
    r["server_tick_ms_p50"] = 0.0;
    r["server_tick_ms_p99"] = 0.0;
    r["server_late_tick_fraction"] = 0.0;
    return;
  }
  const auto& l = *w.latest;
  r["server_tick_ms_p50"] = l.tick_ms_p50;
  r["server_tick_ms_p99"] = l.tick_ms_p99;
  // Late ticks during this run: the difference between the first and the latest stats seen;
  // the server's whole life when only one arrived.
  const bool window = w.first && l.ticks > w.first->ticks;
  const double late = window ? static_cast<double>(l.late_ticks - w.first->late_ticks)
                             : static_cast<double>(l.late_ticks);
  const double ticks =
      window ? static_cast<double>(l.ticks - w.first->ticks) : static_cast<double>(l.ticks);
  r["server_late_tick_fraction"] = ratio(late, ticks);
  r["server_late_tick_fraction_total"] =
      ratio(static_cast<double>(l.late_ticks), static_cast<double>(l.ticks));
  r["server_ticks"] = l.ticks;
  r["server_clients"] = l.clients;
  r["server_encodes"] = l.encodes;
  r["server_encode_cache_hits"] = l.encode_cache_hits;
  r["server_datagrams_out"] = l.datagrams_out;
  r["server_bytes_out"] = l.bytes_out;
  nlohmann::json drops = nlohmann::json::object();
  for (size_t i = 0; i < l.drops.size(); ++i)
    if (l.drops[i] != 0)
      drops[std::string(protocol::drop_name(static_cast<protocol::Drop>(i)))] = l.drops[i];
  r["server_drops"] = drops;
}

}  // namespace

nlohmann::json make_report(const std::vector<ClientResult>& clients, std::vector<float>& ages_ms,
                           const ServerWindow& server, double run_seconds) {
  size_t connected = 0, streaming = 0, verified = 0, players = 0, leaders = 0, rejected = 0;
  double rate_sum = 0, rate_min = 0, bytes_rate_sum = 0, rtt_sum = 0;
  size_t rate_n = 0, rtt_n = 0;
  uint64_t missed = 0, expected = 0, reconnects = 0, decode_errors = 0, verify_failures = 0;
  uint64_t v_bytes = 0, v_agents = 0, v_snapshots = 0, full = 0, snapshots = 0, bytes = 0;
  uint64_t verified_connected = 0;
  std::array<uint64_t, protocol::kDropCount> drops{};
  std::map<std::string, uint64_t> reasons;  // why clients were not streaming at the end
  for (const auto& c : clients) {
    if (c.state != client::ConnectionState::Streaming)
      ++reasons[c.reason.empty() ? std::string("(none)") : c.reason];
    const auto& s = c.stats;
    players += c.player ? 1 : 0;
    leaders += c.player && c.has_leader ? 1 : 0;
    verified += c.verified ? 1 : 0;
    rejected += c.state == client::ConnectionState::Rejected ? 1 : 0;
    streaming += c.state == client::ConnectionState::Streaming ? 1 : 0;
    reconnects += s.reconnects;
    for (size_t i = 0; i < drops.size(); ++i) drops[i] += s.drops[i];
    if (!c.connected) continue;
    ++connected;
    missed += s.snapshots_missed;
    expected += s.snapshots_expected;
    snapshots += s.snapshots;
    bytes += s.bytes;
    full += s.full_snapshots;
    if (c.streaming_s > 0) {
      const double rate = static_cast<double>(s.snapshots) / c.streaming_s;
      rate_min = rate_n == 0 ? rate : std::min(rate_min, rate);
      rate_sum += rate;
      bytes_rate_sum += static_cast<double>(s.bytes) / c.streaming_s;
      ++rate_n;
    }
    if (s.rtt_ms > 0) {
      rtt_sum += s.rtt_ms;
      ++rtt_n;
    }
    if (c.verified) {
      ++verified_connected;
      decode_errors += s.decode_errors;
      verify_failures += s.verify_failures;
      v_bytes += s.snapshot_bytes;
      v_agents += s.snapshot_agents;
      v_snapshots += s.snapshots;
    }
  }

  nlohmann::json r;
  r["clients"] = clients.size();
  r["spectators"] = clients.size() - players;
  r["players"] = players;
  r["leaders_assigned"] = leaders;
  r["connected"] = connected;
  r["streaming_at_end"] = streaming;
  r["rejected"] = rejected;
  r["verified_clients"] = verified;
  r["header_only_clients"] = clients.size() - verified;
  r["seconds"] = run_seconds;
  r["snapshots_per_s"] = ratio(rate_sum, static_cast<double>(rate_n));
  r["snapshots_per_s_min"] = rate_min;
  r["bytes_per_s_per_client"] = ratio(bytes_rate_sum, static_cast<double>(rate_n));
  r["snapshots"] = snapshots;
  r["bytes"] = bytes;
  r["loss"] = ratio(static_cast<double>(missed), static_cast<double>(expected));
  r["snapshots_missed"] = missed;
  r["snapshots_expected"] = expected;
  r["snapshot_age_ms_p50"] = percentile(ages_ms, 50);
  r["snapshot_age_ms_p99"] = percentile(ages_ms, 99);
  r["snapshot_age_samples"] = ages_ms.size();
  r["reconnects"] = reconnects;
  r["rtt_ms_mean"] = ratio(rtt_sum, static_cast<double>(rtt_n));
  r["full_snapshots"] = full;
  r["decode_errors"] = decode_errors;
  r["verify_failures"] = verify_failures;
  r["verify_ok"] = verified_connected > 0 && decode_errors == 0 && verify_failures == 0;
  // 8 × datagram bytes of complete snapshots / agents in them, over the verified clients
  // (header-only clients do not know how many agents a snapshot held).
  r["bits_per_agent_per_snapshot"] =
      ratio(8.0 * static_cast<double>(v_bytes), static_cast<double>(v_agents));
  r["agents_per_snapshot"] = ratio(static_cast<double>(v_agents), static_cast<double>(v_snapshots));
  nlohmann::json d = nlohmann::json::object();
  for (size_t i = 0; i < drops.size(); ++i)
    if (drops[i] != 0)
      d[std::string(protocol::drop_name(static_cast<protocol::Drop>(i)))] = drops[i];
  r["client_drops"] = d;
  r["not_streaming_reasons"] = reasons;
  add_server(r, server);
  return r;
}

std::string format_text(const nlohmann::json& r) {
  std::ostringstream o;
  const auto num = [&](const char* k) { return r.value(k, 0.0); };
  const auto cnt = [&](const char* k) { return r.value(k, uint64_t{0}); };
  o << fmt::format(
      "throng-bots: {} clients ({} spectators, {} players, {} leaders assigned), {:.1f} s\n",
      cnt("clients"), cnt("spectators"), cnt("players"), cnt("leaders_assigned"), num("seconds"));
  o << fmt::format("  connected {}  streaming at end {}  rejected {}  reconnects {}\n",
                   cnt("connected"), cnt("streaming_at_end"), cnt("rejected"), cnt("reconnects"));
  o << fmt::format(
      "  verified (full decode) {}  header-only {}  decode errors {}  verify failures {}\n",
      cnt("verified_clients"), cnt("header_only_clients"), cnt("decode_errors"),
      cnt("verify_failures"));
  o << fmt::format("  per client: {:.1f} snapshots/s (min {:.1f}), {:.0f} B/s, loss {:.2f}%\n",
                   num("snapshots_per_s"), num("snapshots_per_s_min"),
                   num("bytes_per_s_per_client"), 100.0 * num("loss"));
  o << fmt::format("  snapshot age p50 {:.1f} ms, p99 {:.1f} ms; rtt {:.1f} ms\n",
                   num("snapshot_age_ms_p50"), num("snapshot_age_ms_p99"), num("rtt_ms_mean"));
  o << fmt::format(
      "  {:.2f} bits/agent/snapshot over {:.0f} agents per snapshot; {} full snapshots\n",
      num("bits_per_agent_per_snapshot"), num("agents_per_snapshot"), cnt("full_snapshots"));
  o << fmt::format("  server: tick p50 {:.2f} ms, p99 {:.2f} ms, late {:.2f}%{}\n",
                   num("server_tick_ms_p50"), num("server_tick_ms_p99"),
                   100.0 * num("server_late_tick_fraction"),
                   r.value("server_stats_seen", false) ? "" : " (no ServerStats received)");
  return o.str();
}

}  // namespace throng::bots
