// throng-web-vectors: writes test vectors for the JavaScript decoder (client/web/
// throng-protocol.mjs) with the C++ reference, as JSON (tests/web/protocol.test.mjs reads it):
//   - control frames of every type, with the message the C++ decoder reads, and damaged
//     copies (every prefix, single-byte changes) with the C++ decoder's verdict;
//   - Hello frames the JS encoder must reproduce byte for byte;
//   - snapshot streams: Snapshot datagrams as a server sends them over the WebSocket (full
//     snapshots, deltas one, two and four snapshots back, several parts, all kinds, flags and
//     teams, agents coming and going, a tick counter that wraps, seqs that wrap past 0xFFFF as
//     the server's do), each completed snapshot with the view every decoder must reconstruct
//     (EncodedSnapshot::view), and one delta whose baseline_seq says 0xFFFF with client/net's
//     verdict on it;
//   - damaged parts with the C++ decoder's verdict (its drop reason or the agents it read);
//   - kinematics and heading_of on random and extreme inputs.
// Everything is seeded: the same build writes the same file.
//
// Usage: throng-web-vectors OUT.json

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "throng/protocol/control.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"
// client/net's receiver (a private header, as tests/client.cmake uses it): the C++ client's
// verdict on a datagram whose baseline_seq is 0xFFFF.
#include "snapshot_receiver.hpp"

namespace {

namespace p = throng::protocol;
using nlohmann::json;

std::string hex(std::span<const uint8_t> b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  s.reserve(b.size() * 2);
  for (uint8_t c : b) {
    s.push_back(d[c >> 4]);
    s.push_back(d[c & 15]);
  }
  return s;
}

std::string reason_of(p::Drop d) {
  return std::string(p::drop_name(d));
}

json agent_json(const p::AgentState& a) {
  return json::array({a.id, a.x, a.y, a.vx, a.vy, a.heading, a.kind, a.team, a.flags});
}

json agents_json(const std::vector<p::AgentState>& agents) {
  json out = json::array();
  for (const auto& a : agents) out.push_back(agent_json(a));
  return out;
}

// The C++ message in the JS decoder's field names (throng-protocol.mjs).
json bytes_json(std::span<const uint8_t> b) {
  return json(std::vector<int>(b.begin(), b.end()));
}

json message_json(const p::ControlMessage& m) {
  return std::visit(
      [](const auto& v) -> json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, p::Hello>) {
          json j = {{"type", "hello"}, {"version", v.version}};
          if (v.version != p::kProtocolVersion) return j;
          j["role"] = static_cast<int>(v.role);
          j["name"] = v.name;
          j["credentials"] = v.credentials;
          return j;
        } else if constexpr (std::is_same_v<T, p::Welcome>) {
          json scene = {{"name", v.scene.name},
                        {"minX", v.scene.min_x},
                        {"minY", v.scene.min_y},
                        {"maxX", v.scene.max_x},
                        {"maxY", v.scene.max_y}};
          scene["walls"] = json::array();
          for (const auto& w : v.scene.walls)
            scene["walls"].push_back({{"ax", w.ax}, {"ay", w.ay}, {"bx", w.bx}, {"by", w.by}});
          scene["zones"] = json::array();
          for (const auto& z : v.scene.zones)
            scene["zones"].push_back({{"name", z.name},
                                      {"minX", z.min_x},
                                      {"minY", z.min_y},
                                      {"maxX", z.max_x},
                                      {"maxY", z.max_y}});
          scene["teams"] = json::array();
          for (const auto& t : v.scene.teams)
            scene["teams"].push_back({{"id", t.id}, {"name", t.name}, {"color", t.color_rgb}});
          return {{"type", "welcome"},
                  {"sessionId", v.session_id},
                  {"role", static_cast<int>(v.role)},
                  {"tickRate", v.tick_rate},
                  {"snapshotRate", v.snapshot_rate},
                  {"udpPort", v.udp_port},
                  {"encrypted", v.encrypted},
                  {"budgetBps", v.budget_bps},
                  {"tokenExpiryUnixMs", v.token_expiry_unix_ms},
                  {"token", bytes_json(v.token)},
                  {"sessionKey", bytes_json(v.session_key)},
                  {"scene", scene}};
        } else if constexpr (std::is_same_v<T, p::Reject>) {
          return {{"type", "reject"}, {"code", static_cast<int>(v.code)}, {"reason", v.reason}};
        } else if constexpr (std::is_same_v<T, p::Event>) {
          return {{"type", "event"},  {"kind", static_cast<int>(v.kind)},
                  {"tick", v.tick},   {"agentId", v.agent_id},
                  {"value", v.value}, {"text", v.text}};
        } else if constexpr (std::is_same_v<T, p::OperatorCommand>) {
          return {{"type", "operator_command"},
                  {"requestId", v.request_id},
                  {"op", static_cast<int>(v.op)},
                  {"arg", v.arg},
                  {"x", v.x},
                  {"y", v.y},
                  {"radius", v.radius},
                  {"value", v.value},
                  {"text", v.text}};
        } else if constexpr (std::is_same_v<T, p::OperatorResult>) {
          return {{"type", "operator_result"},
                  {"requestId", v.request_id},
                  {"ok", v.ok},
                  {"message", v.message}};
        } else if constexpr (std::is_same_v<T, p::ServerStats>) {
          return {{"type", "server_stats"},
                  {"ticks", v.ticks},
                  {"lateTicks", v.late_ticks},
                  {"tickMsP50", v.tick_ms_p50},
                  {"tickMsP99", v.tick_ms_p99},
                  {"clients", v.clients},
                  {"datagramsIn", v.datagrams_in},
                  {"datagramsOut", v.datagrams_out},
                  {"bytesIn", v.bytes_in},
                  {"bytesOut", v.bytes_out},
                  {"encodes", v.encodes},
                  {"encodeCacheHits", v.encode_cache_hits},
                  {"drops", json(std::vector<uint64_t>(v.drops.begin(), v.drops.end()))}};
        } else if constexpr (std::is_same_v<T, p::Bye>) {
          return {{"type", "bye"}, {"reason", static_cast<int>(v.reason)}, {"text", v.text}};
        } else {
          json tracks = json::array();
          for (const auto& t : v.tracks)
            tracks.push_back({{"id", t.id},
                              {"state", static_cast<int>(t.state)},
                              {"x", t.x},
                              {"y", t.y},
                              {"vx", t.vx},
                              {"vy", t.vy}});
          return {{"type", "track_set"},
                  {"camera", v.camera},
                  {"sequence", v.sequence},
                  {"captureUnixUs", v.capture_unix_us},
                  {"tracks", tracks}};
        }
      },
      m);
}

// What the C++ decoder makes of a frame body (type byte onwards): the message or the reason.
json verdict(std::span<const uint8_t> type_and_body) {
  const auto m = p::decode_message(type_and_body);
  if (!m) return {{"error", reason_of(m.error())}};
  return {{"message", message_json(*m)}};
}

p::Welcome sample_welcome() {
  p::Welcome w;
  w.session_id = 0x01020304;
  w.role = p::Role::Spectator;
  w.tick_rate = 60;
  w.snapshot_rate = 30;
  w.udp_port = 7777;
  w.encrypted = false;
  w.budget_bps = 2'000'000;
  w.token_expiry_unix_ms = 1'700'000'123'456;
  for (size_t i = 0; i < w.token.size(); ++i) w.token[i] = static_cast<uint8_t>(i * 3);
  for (size_t i = 0; i < w.session_key.size(); ++i)
    w.session_key[i] = static_cast<uint8_t>(255 - i);
  w.scene.name = "hall \xC3\xA9t\xC3\xA9";  // "hall été": UTF-8 names survive
  w.scene.min_x = -5.5f;
  w.scene.min_y = 0.25f;
  w.scene.max_x = 34.5f;
  w.scene.max_y = 25.25f;
  w.scene.walls = {{0, 0, 40, 0}, {40, 0, 40, 25}, {7.6f, 5.6f, 8.4f, 6.4f}};
  w.scene.zones = {
      {"room A", 2, 21, 8, 24}, {"capture: pen", 30, 2, 38, 6}, {"exit", 0, 10, 1, 12}};
  w.scene.teams = {{1, "Orange", 0xE69F00}, {2, "Sky blue", 0x56B4E9}, {255, "Team 255", 0x123456}};
  return w;
}

std::vector<p::ControlMessage> sample_messages() {
  std::vector<p::ControlMessage> out;
  out.emplace_back(p::Hello{p::kProtocolVersion, p::Role::Operator, "ann", "secret"});
  out.emplace_back(p::Hello{1, p::Role::Spectator, "old", ""});
  out.emplace_back(sample_welcome());
  p::Welcome bare;
  bare.scene.name = "bare";
  bare.scene.max_x = 10;
  bare.scene.max_y = 10;
  out.emplace_back(bare);
  for (int code = 0; code <= 4; ++code)
    out.emplace_back(p::Reject{static_cast<p::RejectCode>(code), "reason " + std::to_string(code)});
  for (int kind = 0; kind <= 11; ++kind)
    out.emplace_back(p::Event{static_cast<p::EventKind>(kind), 1000u + static_cast<uint32_t>(kind),
                              0xFFFFFFF0u + static_cast<uint32_t>(kind), -5 + kind * 7,
                              kind % 2 ? "Orange" : ""});
  p::OperatorCommand cmd;
  cmd.request_id = 9;
  cmd.op = p::OperatorOp::DespawnArea;
  cmd.x = 2;
  cmd.y = -3.5f;
  cmd.radius = 1.5f;
  cmd.value = 0.25f;
  cmd.text = "zone";
  out.emplace_back(cmd);
  out.emplace_back(p::OperatorCommand{10, p::OperatorOp::RelearnBackground, 0, 0, 0, "floor"});
  out.emplace_back(p::OperatorResult{9, true, "done"});
  p::ServerStats st;
  st.ticks = 123456789012ull;
  st.late_ticks = 3;
  st.tick_ms_p50 = 1.25f;
  st.tick_ms_p99 = 4.5f;
  st.clients = 17;
  st.datagrams_in = 1;
  st.datagrams_out = 2;
  st.bytes_in = 3;
  st.bytes_out = 4;
  st.encodes = 5;
  st.encode_cache_hits = 6;
  for (size_t i = 0; i < st.drops.size(); ++i) st.drops[i] = i * 11;
  out.emplace_back(st);
  for (int r = 0; r <= 4; ++r)
    out.emplace_back(p::Bye{static_cast<p::ByeReason>(r), r == 4 ? "too slow" : ""});
  p::TrackSet ts;
  ts.camera = "cam";
  ts.sequence = 3;
  ts.capture_unix_us = 1'700'000'000'000'000ull;
  ts.tracks = {{7, p::TrackState::Confirmed, 1.5f, 2, 0.5f, -0.25f},
               {8, p::TrackState::Lost, 0, 0, 0, 0}};
  out.emplace_back(ts);
  return out;
}

json control_vectors(std::mt19937& rng) {
  json frames = json::array();
  json damaged = json::array();
  for (const auto& m : sample_messages()) {
    const auto frame = p::encode_frame(m);
    const std::span<const uint8_t> body(frame.data() + 4, frame.size() - 4);
    frames.push_back({{"hex", hex(frame)}, {"expect", verdict(body)}});
    // Every prefix of the body (what a cut frame reads as), and single-byte changes.
    for (size_t n = 0; n < body.size(); ++n) {
      damaged.push_back({{"hex", hex(body.first(n))}, {"expect", verdict(body.first(n))}});
    }
    std::vector<uint8_t> changed(body.begin(), body.end());
    std::uniform_int_distribution<size_t> at(0, changed.size() - 1);
    for (int k = 0; k < 24; ++k) {
      const size_t i = at(rng);
      const uint8_t old = changed[i];
      changed[i] = static_cast<uint8_t>(rng());
      damaged.push_back({{"hex", hex(changed)}, {"expect", verdict(changed)}});
      changed[i] = old;
    }
    changed.push_back(0);  // a trailing byte
    damaged.push_back({{"hex", hex(changed)}, {"expect", verdict(changed)}});
  }
  // Strings at their limits and beyond; invalid UTF-8 on the wire.
  std::string long_name;
  for (int i = 0; i < 40; ++i) long_name += "\xC3\xA9";  // 80 bytes of "é"
  json hellos = json::array();
  for (const std::string& name : {std::string("browser"), std::string(), long_name}) {
    const auto frame = p::encode_frame(p::Hello{p::kProtocolVersion, p::Role::Spectator, name, ""});
    hellos.push_back({{"name", name}, {"role", 0}, {"hex", hex(frame)}});
  }
  const auto bye = p::encode_frame(p::Bye{p::ByeReason::Normal, "page closed"});
  std::vector<uint8_t> bad_utf8 = {4, 7, 0, 0, 0, 0, 0, 0, 0,    0,   0,
                                   0, 0, 0, 0, 0, 0, 2, 0, 0xC0, 0x80};
  damaged.push_back({{"hex", hex(bad_utf8)}, {"expect", verdict(bad_utf8)}});
  return {{"frames", frames},
          {"damaged", damaged},
          {"hellos", hellos},
          {"bye", {{"reason", 0}, {"text", "page closed"}, {"hex", hex(bye)}}}};
}

// ---- Snapshot streams ---------------------------------------------------------------------

struct World {
  struct Body {
    uint32_t id;
    double x, y, vx, vy;
    uint8_t kind, team, flags;
    float heading;  // NaN: the velocity's
  };
  std::vector<Body> bodies;
  uint32_t next_id = 1;
};

struct StreamSpec {
  std::string name;
  p::Quantization q;
  uint32_t first_tick;
  uint32_t ticks_per_snapshot;
  size_t agents;
  size_t max_part_bytes;
  int snapshots;
};

json stream_vectors(const StreamSpec& s, std::mt19937& rng, json& damaged_parts) {
  std::uniform_real_distribution<double> ux(s.q.min_x, s.q.max_x), uy(s.q.min_y, s.q.max_y);
  std::uniform_real_distribution<double> uv(-1.6, 1.6), u01(0, 1);
  World w;
  auto spawn = [&] {
    World::Body b;
    b.id = w.next_id;
    w.next_id += 1 + static_cast<uint32_t>(rng() % 3);  // ids with gaps, as after despawns
    b.x = ux(rng);
    b.y = uy(rng);
    const double r = u01(rng);
    b.vx = r < 0.1 ? 0 : uv(rng);  // some at rest: held agents
    b.vy = r < 0.1 ? 0 : uv(rng);
    const double k = u01(rng);
    b.kind = k < 0.8 ? 0 : k < 0.93 ? 1 : 2;
    b.team = static_cast<uint8_t>(u01(rng) < 0.3 ? 1 + rng() % 4 : 0);
    b.flags = static_cast<uint8_t>(rng() % 16);
    if (b.kind != 1) b.flags &= static_cast<uint8_t>(~p::kFlagGhost);
    b.heading = (b.flags & p::kFlagHeadingFree) ? static_cast<float>(u01(rng) * 6.283)
                                                : std::numeric_limits<float>::quiet_NaN();
    w.bodies.push_back(b);
  };
  for (size_t i = 0; i < s.agents; ++i) spawn();

  auto target_at = [&](uint32_t tick, const p::View* prev) {
    p::View v;
    v.tick = tick;
    for (const auto& b : w.bodies) {
      uint16_t fallback = 0;
      if (prev) {
        for (const auto& a : prev->agents)
          if (a.id == b.id) fallback = a.heading;
      }
      v.agents.push_back(s.q.quantize(b.id, static_cast<float>(b.x), static_cast<float>(b.y),
                                      static_cast<float>(b.vx), static_cast<float>(b.vy), b.heading,
                                      static_cast<p::WireKind>(b.kind), b.team, b.flags, fallback));
    }
    return v;
  };

  struct Sent {
    uint16_t seq;
    p::ViewPtr view;
  };
  std::vector<Sent> sent;
  json datagrams = json::array();
  const uint32_t session = 0xC0FFEE00u + static_cast<uint32_t>(s.snapshots);
  uint64_t packet = 1;
  uint16_t seq = 65530;  // wraps within the stream, skipping 0xFFFF as the server does
  json baseline_none;    // a delta whose datagram says baseline_seq 0xFFFF ("none")
  uint32_t tick = s.first_tick;
  const double dt = static_cast<double>(s.ticks_per_snapshot) / s.q.tick_rate;
  for (int n = 0; n < s.snapshots; ++n) {
    // Move, turn, come and go.
    for (auto& b : w.bodies) {
      if (b.vx != 0 || b.vy != 0 || u01(rng) < 0.05) {
        b.vx += (u01(rng) - 0.5) * 0.4;
        b.vy += (u01(rng) - 0.5) * 0.4;
      }
      b.x += b.vx * dt;
      b.y += b.vy * dt;
      if (b.x < s.q.min_x || b.x > s.q.max_x) b.vx = -b.vx;
      if (b.y < s.q.min_y || b.y > s.q.max_y) b.vy = -b.vy;
      if (u01(rng) < 0.02) b.flags ^= p::kFlagLeader;  // attributes change
      if (u01(rng) < 0.01) b.team = static_cast<uint8_t>(rng() % 5);
    }
    std::erase_if(w.bodies, [&](const World::Body&) { return u01(rng) < 0.03; });
    const size_t births = s.agents > w.bodies.size() ? s.agents - w.bodies.size() : 0;
    for (size_t i = 0; i < births; ++i) spawn();

    // Baseline: none at first and every 9th, else 1, 2 or 4 snapshots back.
    const Sent* base = nullptr;
    if (n % 9 != 0) {
      const size_t back = std::array<size_t, 3>{1, 2, 4}[static_cast<size_t>(n) % 3];
      if (sent.size() >= back) base = &sent[sent.size() - back];
    }
    const p::View target = target_at(tick, sent.empty() ? nullptr : sent.back().view.get());
    p::EncodeOptions opt;
    opt.max_part_bytes = s.max_part_bytes;
    const uint64_t tick_us = 1'700'000'000'000'000ull + static_cast<uint64_t>(n) * 33'333;
    const auto enc =
        p::encode_snapshot(s.q, base ? base->view.get() : nullptr, target, tick_us, opt);
    for (size_t i = 0; i < enc.parts.size(); ++i) {
      p::SnapshotPacketHeader h;
      h.session_id = session;
      h.packet = packet++;
      h.seq = seq;
      h.baseline_seq = base ? base->seq : p::kNoBaselineSeq;
      h.ack_packet = static_cast<uint64_t>(n);
      const auto head = p::write_snapshot_header(h);
      std::vector<uint8_t> d(head.begin(), head.end());
      d.insert(d.end(), enc.parts[i].begin(), enc.parts[i].end());
      json j = {{"hex", hex(d)}};
      if (i + 1 == enc.parts.size()) {
        j["complete"] = {{"seq", seq},
                         {"tick", enc.view->tick},
                         {"tickTimeUs", tick_us},
                         {"full", base == nullptr},
                         {"parts", enc.parts.size()},
                         {"agents", agents_json(enc.view->agents)}};
      }
      datagrams.push_back(j);
      // The first delta again, its baseline_seq 0xFFFF: SPEC §6.1 never uses that seq, so it
      // names no baseline, and a delta part under it is refused, as the C++ client does.
      if (base != nullptr && i == 0 && baseline_none.is_null()) {
        p::SnapshotPacketHeader none = h;
        none.baseline_seq = p::kNoBaselineSeq;
        const auto none_head = p::write_snapshot_header(none);
        std::vector<uint8_t> nd(none_head.begin(), none_head.end());
        nd.insert(nd.end(), enc.parts[i].begin(), enc.parts[i].end());
        throng::client::detail::ReceiverCounters counters;
        throng::client::detail::SnapshotReceiver rx(s.q, true, counters);
        const bool completed = rx.on_part(none, enc.parts[i], nd.size()).has_value();
        json error = nullptr;
        for (size_t r = 0; r < counters.drops.size(); ++r) {
          if (counters.drops[r] != 0) error = reason_of(static_cast<p::Drop>(r));
        }
        baseline_none = {{"afterDatagram", datagrams.size() - 1},
                         {"hex", hex(nd)},
                         {"completed", completed},
                         {"error", error}};
      }
      // Damaged copies of some parts, with the baseline they were coded against: what the C++
      // decoder says about each.
      if (n % 4 == 1 && i == 0) {
        const p::View* bv = base ? base->view.get() : nullptr;
        const std::vector<uint8_t>& part = enc.parts[i];
        std::uniform_int_distribution<size_t> at(0, part.size() - 1);
        json cases = json::array();
        for (int k = 0; k < 40; ++k) {
          std::vector<uint8_t> bad = part;
          if (k < 8) {
            bad.resize(at(rng));  // cut short
          } else {
            bad[at(rng)] ^= static_cast<uint8_t>(1 + rng() % 255);
          }
          const auto r = p::decode_part(s.q, bv, bad);
          json e = {{"hex", hex(bad)}};
          if (r) {
            e["agents"] = agents_json(r->agents);
          } else {
            e["error"] = reason_of(r.error());
          }
          cases.push_back(e);
        }
        damaged_parts.push_back(
            {{"stream", s.name},
             {"baseline",
              bv ? json{{"tick", bv->tick}, {"agents", agents_json(bv->agents)}} : json(nullptr)},
             {"cases", cases}});
      }
    }
    sent.push_back({seq, enc.view});
    if (sent.size() > 32) sent.erase(sent.begin());
    seq = seq == p::kNoBaselineSeq - 1 ? 0 : static_cast<uint16_t>(seq + 1);
    tick += s.ticks_per_snapshot;
  }
  p::Welcome welcome = sample_welcome();
  welcome.session_id = session;
  welcome.tick_rate = s.q.tick_rate;
  welcome.scene.min_x = s.q.min_x;
  welcome.scene.min_y = s.q.min_y;
  welcome.scene.max_x = s.q.max_x;
  welcome.scene.max_y = s.q.max_y;
  return {{"name", s.name},
          {"sessionId", session},
          {"welcome", hex(p::encode_frame(welcome))},
          {"tickRate", s.q.tick_rate},
          {"datagrams", datagrams},
          {"baselineNone", baseline_none}};
}

json kinematics_vectors(std::mt19937& rng) {
  json heading = json::array(), predict = json::array(), derive = json::array();
  const std::vector<int> edges = {-32768, -32767, -1000, -51, -3, -1, 0, 1, 2, 4, 47, 1000, 32767};
  for (int vx : edges)
    for (int vy : edges) {
      if (vx == 0 && vy == 0) continue;
      heading.push_back(
          {vx, vy, p::heading_of(static_cast<int16_t>(vx), static_cast<int16_t>(vy))});
    }
  std::uniform_int_distribution<int> v16(-32768, 32767), small(-300, 300);
  std::uniform_int_distribution<int> pos(0, 65535), disp(-65535, 65535);
  for (int i = 0; i < 400; ++i) {
    const auto vx = static_cast<int16_t>(i % 2 ? v16(rng) : small(rng));
    const auto vy = static_cast<int16_t>(i % 3 ? v16(rng) : small(rng));
    if (vx != 0 || vy != 0) heading.push_back({vx, vy, p::heading_of(vx, vy)});
  }
  const std::vector<uint32_t> tick_edges = {0,    1,    2,    3,      4,          7,
                                            1023, 1024, 1025, 100000, 0xFFFFFFFEu};
  const std::vector<uint16_t> rates = {1, 30, 50, 60, 64, 120, 65535};
  for (int i = 0; i < 600; ++i) {
    const uint32_t ticks = i < 300 ? tick_edges[static_cast<size_t>(i) % tick_edges.size()]
                                   : static_cast<uint32_t>(rng());
    const uint16_t rate = rates[static_cast<size_t>(i / 3) % rates.size()];
    const auto pp = static_cast<uint16_t>(pos(rng));
    const auto v = static_cast<int16_t>(i % 2 ? v16(rng) : small(rng));
    predict.push_back({pp, v, ticks, rate, p::predict_position(pp, v, ticks, rate)});
    const int32_t d = i % 2 ? disp(rng) : small(rng);
    derive.push_back({v, d, ticks, rate, p::derive_velocity(v, d, ticks, rate)});
  }
  return {{"headingOf", heading}, {"predictPosition", predict}, {"deriveVelocity", derive}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.json\n", argv[0]);
    return 2;
  }
  std::mt19937 rng(20261213);
  json out;
  out["protocolVersion"] = p::kProtocolVersion;
  out["control"] = control_vectors(rng);
  json damaged_parts = json::array();
  out["streams"] = json::array();
  const std::vector<StreamSpec> specs = {
      // Small parts: several per snapshot; a tick counter that wraps through 2^32.
      {"hall", p::Quantization{0, 0, 40, 25, 60}, 0xFFFFFFD0u, 2, 160, 120, 40},
      // A large floor (16-bit coordinates, different widths per axis), an odd rate, default
      // parts, longer intervals.
      {"field", p::Quantization{-300, -50.5f, 350, 149.5f, 50}, 1000, 5, 1200, 1100, 24},
  };
  for (const auto& s : specs) out["streams"].push_back(stream_vectors(s, rng, damaged_parts));
  out["damagedParts"] = damaged_parts;
  out["kinematics"] = kinematics_vectors(rng);
  std::ofstream f(argv[1]);
  f << out.dump() << '\n';
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
