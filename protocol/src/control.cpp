// TCP control frames (SPEC.md §3): u32 LE length of what follows, u8 type, body. Every body is
// a fixed sequence of little-endian fields; strings are u16 length + UTF-8. Decoders read every
// field, then check once (ByteReader), then check ranges; trailing bytes are an error.

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "throng/protocol/bytes.hpp"
#include "throng/protocol/control.hpp"
#include "utf8.hpp"

namespace throng::protocol {

namespace {

// Wire type of each message: its variant index + 1 (0 is never a valid type), SPEC.md §3.1.
template <class M, size_t I = 0>
constexpr uint8_t type_of() {
  if constexpr (std::is_same_v<M, std::variant_alternative_t<I, ControlMessage>>) {
    return static_cast<uint8_t>(I + 1);
  } else {
    return type_of<M, I + 1>();
  }
}

// Strings are made valid UTF-8 and cut (at a character boundary) to the protocol's limit, so an
// encoder never produces a frame its own decoder rejects.
void put_str(ByteWriter& w, std::string_view s, size_t max) {
  const std::string clean = utf8_sanitize(s);
  w.str(utf8_prefix(clean, max));
}

void put_rect(ByteWriter& w, float a, float b, float c, float d) {
  w.f32(a);
  w.f32(b);
  w.f32(c);
  w.f32(d);
}

void write_body(ByteWriter& w, const Hello& m) {
  w.u16(m.version);
  w.u8(static_cast<uint8_t>(m.role));
  put_str(w, m.name, kMaxNameBytes);
  put_str(w, m.credentials, kMaxCredentialBytes);
}

void write_body(ByteWriter& w, const Welcome& m) {
  w.u32(m.session_id);
  w.u8(static_cast<uint8_t>(m.role));
  w.u16(m.tick_rate);
  w.u16(m.snapshot_rate);
  w.u16(m.udp_port);
  w.u8(m.encrypted ? 1 : 0);
  w.u32(m.budget_bps);
  w.u64(m.token_expiry_unix_ms);
  w.bytes(m.token);
  w.bytes(m.session_key);
  const SceneInfo& s = m.scene;
  put_str(w, s.name, kMaxNameBytes);
  put_rect(w, s.min_x, s.min_y, s.max_x, s.max_y);
  const auto cap = [](size_t n) { return static_cast<uint16_t>(std::min<size_t>(n, 0xFFFF)); };
  const uint16_t nw = cap(s.walls.size());
  w.u16(nw);
  for (size_t i = 0; i < nw; ++i)
    put_rect(w, s.walls[i].ax, s.walls[i].ay, s.walls[i].bx, s.walls[i].by);
  const uint16_t nz = cap(s.zones.size());
  w.u16(nz);
  for (size_t i = 0; i < nz; ++i) {
    const ZoneInfo& z = s.zones[i];
    put_str(w, z.name, kMaxNameBytes);
    put_rect(w, z.min_x, z.min_y, z.max_x, z.max_y);
  }
  const auto nt = static_cast<uint8_t>(std::min<size_t>(s.teams.size(), 255));
  w.u8(nt);
  for (size_t i = 0; i < nt; ++i) {
    const TeamInfo& t = s.teams[i];
    w.u8(t.id);
    put_str(w, t.name, kMaxNameBytes);
    w.u32(t.color_rgb & 0xFFFFFFu);
  }
}

void write_body(ByteWriter& w, const Reject& m) {
  w.u8(static_cast<uint8_t>(m.code));
  put_str(w, m.reason, kMaxTextBytes);
}

void write_body(ByteWriter& w, const Event& m) {
  w.u8(static_cast<uint8_t>(m.kind));
  w.u32(m.tick);
  w.u32(m.agent_id);
  w.i32(m.value);
  put_str(w, m.text, kMaxTextBytes);
}

void write_body(ByteWriter& w, const OperatorCommand& m) {
  w.u32(m.request_id);
  w.u8(static_cast<uint8_t>(m.op));
  w.i32(m.arg);
  w.f32(m.x);
  w.f32(m.y);
  w.f32(m.radius);
  w.f32(m.value);
  put_str(w, m.text, kMaxTextBytes);
}

void write_body(ByteWriter& w, const OperatorResult& m) {
  w.u32(m.request_id);
  w.u8(m.ok ? 1 : 0);
  put_str(w, m.message, kMaxTextBytes);
}

void write_body(ByteWriter& w, const ServerStats& m) {
  w.u64(m.ticks);
  w.u64(m.late_ticks);
  w.f32(m.tick_ms_p50);
  w.f32(m.tick_ms_p99);
  w.u32(m.clients);
  w.u64(m.datagrams_in);
  w.u64(m.datagrams_out);
  w.u64(m.bytes_in);
  w.u64(m.bytes_out);
  w.u64(m.encodes);
  w.u64(m.encode_cache_hits);
  w.u8(static_cast<uint8_t>(kDropCount));
  for (uint64_t d : m.drops) w.u64(d);
}

void write_body(ByteWriter& w, const Bye& m) {
  w.u8(static_cast<uint8_t>(m.reason));
  put_str(w, m.text, kMaxTextBytes);
}

// Tracks beyond kMaxTracks are cut (the encoder never writes a frame its decoder rejects).
void write_body(ByteWriter& w, const TrackSet& m) {
  put_str(w, m.camera, kMaxNameBytes);
  w.u32(m.sequence);
  w.u64(m.capture_unix_us);
  const auto n = static_cast<uint16_t>(std::min(m.tracks.size(), kMaxTracks));
  w.u16(n);
  for (size_t i = 0; i < n; ++i) {
    const TrackInfo& t = m.tracks[i];
    w.u32(t.id);
    w.u8(static_cast<uint8_t>(t.state));
    w.f32(t.x);
    w.f32(t.y);
    w.f32(t.vx);
    w.f32(t.vy);
  }
}

bool finite4(float a, float b, float c, float d) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d);
}

// Reads a string and checks it is UTF-8; failures mark the reader.
std::string get_str(ByteReader& r, size_t max, bool& bad) {
  std::string s = r.str(max);
  if (!utf8_valid(s)) bad = true;
  return s;
}

Expected<ControlMessage> finish(ByteReader& r, bool bad, ControlMessage m) {
  if (r.failed()) return Drop::Truncated;
  if (bad || r.remaining() != 0) return Drop::BadValue;
  return m;
}

Expected<ControlMessage> read_hello(ByteReader& r) {
  Hello m;
  m.version = r.u16();
  if (r.failed()) return Drop::Truncated;
  // The version is the only field every protocol version shares: a Hello of another version is
  // returned with the rest unread, so the server can answer with a Reject naming both versions.
  if (m.version != kProtocolVersion) return ControlMessage(std::move(m));
  const uint8_t role = r.u8();
  bool bad = role > static_cast<uint8_t>(Role::Vision);
  m.role = static_cast<Role>(role);
  m.name = get_str(r, kMaxNameBytes, bad);
  m.credentials = get_str(r, kMaxCredentialBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_welcome(ByteReader& r) {
  Welcome m;
  m.session_id = r.u32();
  const uint8_t role = r.u8();
  bool bad = role > static_cast<uint8_t>(Role::Vision);
  m.role = static_cast<Role>(role);
  m.tick_rate = r.u16();
  m.snapshot_rate = r.u16();
  m.udp_port = r.u16();
  const uint8_t enc = r.u8();
  bad = bad || enc > 1 || m.tick_rate == 0 || m.snapshot_rate == 0;
  m.encrypted = enc == 1;
  m.budget_bps = r.u32();
  m.token_expiry_unix_ms = r.u64();
  r.bytes(m.token);
  r.bytes(m.session_key);
  SceneInfo& s = m.scene;
  s.name = get_str(r, kMaxNameBytes, bad);
  s.min_x = r.f32();
  s.min_y = r.f32();
  s.max_x = r.f32();
  s.max_y = r.f32();
  bad = bad || !finite4(s.min_x, s.min_y, s.max_x, s.max_y) || !(s.min_x < s.max_x) ||
        !(s.min_y < s.max_y);
  // Counts are checked against the bytes left before anything is allocated for them.
  const uint16_t nw = r.u16();
  if (r.failed() || r.remaining() < size_t{nw} * 16) return Drop::Truncated;
  s.walls.resize(nw);
  for (WallInfo& wl : s.walls) {
    wl.ax = r.f32();
    wl.ay = r.f32();
    wl.bx = r.f32();
    wl.by = r.f32();
    bad = bad || !finite4(wl.ax, wl.ay, wl.bx, wl.by);
  }
  const uint16_t nz = r.u16();
  if (r.failed() || r.remaining() < size_t{nz} * 18) return Drop::Truncated;
  s.zones.resize(nz);
  for (ZoneInfo& z : s.zones) {
    z.name = get_str(r, kMaxNameBytes, bad);
    z.min_x = r.f32();
    z.min_y = r.f32();
    z.max_x = r.f32();
    z.max_y = r.f32();
    bad = bad || !finite4(z.min_x, z.min_y, z.max_x, z.max_y);
  }
  const uint8_t nt = r.u8();
  if (r.failed() || r.remaining() < size_t{nt} * 7) return Drop::Truncated;
  s.teams.resize(nt);
  for (TeamInfo& t : s.teams) {
    t.id = r.u8();
    t.name = get_str(r, kMaxNameBytes, bad);
    t.color_rgb = r.u32();
    bad = bad || t.id == 0 || t.color_rgb > 0xFFFFFFu;
  }
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_reject(ByteReader& r) {
  Reject m;
  const uint8_t code = r.u8();
  bool bad = code > static_cast<uint8_t>(RejectCode::ShuttingDown);
  m.code = static_cast<RejectCode>(code);
  m.reason = get_str(r, kMaxTextBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_event(ByteReader& r) {
  Event m;
  const uint8_t kind = r.u8();
  bool bad = kind > static_cast<uint8_t>(EventKind::ExitFlow);
  m.kind = static_cast<EventKind>(kind);
  m.tick = r.u32();
  m.agent_id = r.u32();
  m.value = r.i32();
  m.text = get_str(r, kMaxTextBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_operator_command(ByteReader& r) {
  OperatorCommand m;
  m.request_id = r.u32();
  const uint8_t op = r.u8();
  bool bad = op >= kOperatorOpCount;
  m.op = static_cast<OperatorOp>(op);
  m.arg = r.i32();
  m.x = r.f32();
  m.y = r.f32();
  m.radius = r.f32();
  m.value = r.f32();
  bad = bad || !finite4(m.x, m.y, m.radius, m.value);
  m.text = get_str(r, kMaxTextBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_operator_result(ByteReader& r) {
  OperatorResult m;
  m.request_id = r.u32();
  const uint8_t ok = r.u8();
  bool bad = ok > 1;
  m.ok = ok == 1;
  m.message = get_str(r, kMaxTextBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_server_stats(ByteReader& r) {
  ServerStats m;
  m.ticks = r.u64();
  m.late_ticks = r.u64();
  m.tick_ms_p50 = r.f32();
  m.tick_ms_p99 = r.f32();
  m.clients = r.u32();
  m.datagrams_in = r.u64();
  m.datagrams_out = r.u64();
  m.bytes_in = r.u64();
  m.bytes_out = r.u64();
  m.encodes = r.u64();
  m.encode_cache_hits = r.u64();
  // A sender may know more or fewer drop reasons (SPEC.md §3.9): unknown ones are skipped,
  // missing ones read as zero.
  const uint8_t n = r.u8();
  for (size_t i = 0; i < n; ++i) {
    const uint64_t d = r.u64();
    if (i < kDropCount) m.drops[i] = d;
  }
  const bool bad = !std::isfinite(m.tick_ms_p50) || !std::isfinite(m.tick_ms_p99);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_bye(ByteReader& r) {
  Bye m;
  const uint8_t reason = r.u8();
  bool bad = reason > static_cast<uint8_t>(ByeReason::SlowReader);
  m.reason = static_cast<ByeReason>(reason);
  m.text = get_str(r, kMaxTextBytes, bad);
  return finish(r, bad, std::move(m));
}

Expected<ControlMessage> read_track_set(ByteReader& r) {
  constexpr size_t kTrackBytes = 21;  // id u32, state u8, x y vx vy f32
  TrackSet m;
  bool bad = false;
  m.camera = get_str(r, kMaxNameBytes, bad);
  m.sequence = r.u32();
  m.capture_unix_us = r.u64();
  const uint16_t n = r.u16();
  if (r.failed()) return Drop::Truncated;
  if (n > kMaxTracks) return Drop::BadValue;
  // The count is checked against the bytes left before anything is allocated for it.
  if (r.remaining() < size_t{n} * kTrackBytes) return Drop::Truncated;
  m.tracks.resize(n);
  for (TrackInfo& t : m.tracks) {
    t.id = r.u32();
    const uint8_t state = r.u8();
    bad = bad || state > static_cast<uint8_t>(TrackState::Lost);
    t.state = static_cast<TrackState>(state);
    t.x = r.f32();
    t.y = r.f32();
    t.vx = r.f32();
    t.vy = r.f32();
    bad = bad || !finite4(t.x, t.y, t.vx, t.vy);
  }
  return finish(r, bad, std::move(m));
}

}  // namespace

std::vector<uint8_t> encode_frame(const ControlMessage& message) {
  std::vector<uint8_t> out(4, 0);  // length, filled in below
  ByteWriter w(out);
  std::visit(
      [&](const auto& m) {
        w.u8(type_of<std::decay_t<decltype(m)>>());
        write_body(w, m);
      },
      message);
  const auto len = static_cast<uint32_t>(out.size() - 4);
  for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(len >> (8 * i));
  return out;
}

Expected<ControlMessage> decode_message(std::span<const uint8_t> type_and_body) {
  if (type_and_body.empty()) return Drop::Truncated;
  if (type_and_body.size() > kMaxFrameBytes) return Drop::Oversized;
  ByteReader r(type_and_body.subspan(1));
  switch (type_and_body[0]) {
    case type_of<Hello>():
      return read_hello(r);
    case type_of<Welcome>():
      return read_welcome(r);
    case type_of<Reject>():
      return read_reject(r);
    case type_of<Event>():
      return read_event(r);
    case type_of<OperatorCommand>():
      return read_operator_command(r);
    case type_of<OperatorResult>():
      return read_operator_result(r);
    case type_of<ServerStats>():
      return read_server_stats(r);
    case type_of<Bye>():
      return read_bye(r);
    case type_of<TrackSet>():
      return read_track_set(r);
    default:
      return Drop::BadType;
  }
}

void FrameParser::feed(std::span<const uint8_t> bytes) {
  if (broken_) return;  // the stream is unframed from here on: keep nothing
  // Compact once the consumed prefix dominates, so the buffer stays O(one frame).
  if (head_ > 0 && head_ * 2 >= buf_.size()) {
    buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
  buf_.insert(buf_.end(), bytes.begin(), bytes.end());
}

std::optional<Expected<ControlMessage>> FrameParser::next() {
  if (broken_) return std::nullopt;
  if (buffered() < 4) return std::nullopt;
  uint32_t len = 0;
  for (int i = 0; i < 4; ++i) len |= static_cast<uint32_t>(buf_[head_ + i]) << (8 * i);
  if (len > max_) {
    broken_ = true;
    buf_.clear();
    head_ = 0;
    return Expected<ControlMessage>(Drop::Oversized);
  }
  if (buffered() < size_t{4} + len) return std::nullopt;
  const std::span<const uint8_t> frame(buf_.data() + head_ + 4, len);
  head_ += size_t{4} + len;
  auto result = decode_message(frame);
  if (head_ == buf_.size()) {
    buf_.clear();
    head_ = 0;
  }
  return result;
}

}  // namespace throng::protocol
