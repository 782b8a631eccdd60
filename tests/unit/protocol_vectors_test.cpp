// The test vectors of protocol/SPEC.md §9, byte for byte. Each vector is checked two ways: the
// encoder must produce exactly these bytes, and a reader written here from the spec alone (not
// the codec's own decoder) must find the fields the spec says — for snapshot parts the whole
// body, through a range decoder and grammar transcribed from §5.4 – 5.8. A change that breaks one
// of these breaks every peer built from the spec: bump kProtocolVersion and update SPEC.md.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "throng/protocol/control.hpp"
#include "throng/protocol/crypto.hpp"
#include "throng/protocol/packet.hpp"
#include "throng/protocol/snapshot.hpp"

namespace throng::protocol {
namespace {

std::vector<uint8_t> from_hex(std::string_view h) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < h.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(std::stoi(std::string(h.substr(i, 2)), nullptr, 16)));
  }
  return out;
}

// Little-endian field reads straight from SPEC.md §2, independent of ByteReader.
uint64_t le(const std::vector<uint8_t>& b, size_t at, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t{b.at(at + i)} << (8 * i);
  return v;
}

// SPEC.md §9.1
constexpr std::string_view kHello = "0b000000010200010300616e6e0000";
// SPEC.md §9.2
constexpr std::string_view kReject =
    "3a0000000300360070726f746f636f6c2076657273696f6e2031206e6f7420737570706f727465643b2074686973"
    "2073657276657220737065616b732032";
// SPEC.md §9.3
constexpr std::string_view kUpdate =
    "0507000000010000000000000003050003000000640038ff01ed80f1b4e8c547662a8124fd606da131";
// SPEC.md §9.4
constexpr std::string_view kSnapshotHeader = "040700000002000000000000000a0008000100000000000000";
// SPEC.md §9.5 – 9.7
constexpr std::string_view kFull =
    "64000000ffffffff00401e18240a0600000100000000ffffffffc4fe50fa1f592b4001195200000000";
constexpr std::string_view kDelta =
    "660000006400000035c21e18240a0600000100000000ffffffff06637ac25c05a2e2000000";
constexpr std::string_view kEmpty = "07000000ffffffff0000000000000000000100000000ffffffff00000000";
// SPEC.md §9.8
constexpr std::string_view kTrackSet =
    "2900000009030063616d0300000000401e18240a0600010007000000010000c03f000000400000003f000080be";
// SPEC.md §9.9
constexpr std::string_view kDespawnArea =
    "1c0000000501000000070000000000000040000040400000c03f000000000000";
// SPEC.md §9.10
constexpr std::string_view kRelearn =
    "2100000005020000000a00000000000000000000000000000000000000000500666c6f6f72";

const Quantization kQ{0, 0, 10, 10, 60};

SessionKey vector_key() {
  SessionKey k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(i);
  return k;
}

View vector_baseline() {
  View a;
  a.tick = 100;
  AgentState s1;
  s1.id = 1;
  s1.x = 500;
  s1.y = 250;
  s1.vx = 50;
  s1.heading = 0;
  s1.team = 1;
  AgentState s2;
  s2.id = 2;
  s2.x = 0;
  s2.y = 1000;
  s2.heading = 256;
  s2.kind = 1;
  s2.flags = kFlagHeadingFree;
  a.agents = {s1, s2};
  return a;
}

View vector_target() {
  const View a = vector_baseline();
  View b;
  b.tick = 102;
  AgentState m1 = a.agents[0];
  m1.x = 503;
  m1.y = 251;
  m1.vx = 51;  // given, not sent: a kept agent's velocity is derived
  m1.heading = heading_of(51, 0);
  AgentState s3;
  s3.id = 5;
  s3.x = 10;
  s3.y = 20;
  s3.vx = -3;
  s3.vy = 4;
  s3.heading = heading_of(-3, 4);
  s3.team = 1;
  b.agents = {m1, a.agents[1], s3};
  return b;
}

// The snapshot body read from SPEC.md §5.4 and §5.6 – 5.8 alone (not the codec's decoder):
// range decoder, adaptive-rate probabilities, value models, the part grammar. Enough of it for
// the vectors (one part covering every id).
class SpecBodyReader {
public:
  SpecBodyReader(const std::vector<uint8_t>& body) : in_(body) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
  }
  struct P {
    uint32_t p = 16384, n = 0;
  };
  struct Value {
    P zero, exp[31], top[32], tree[57];
  };
  uint32_t bit(P& m) {  // §5.6
    const uint32_t bound = (range_ >> 15) * m.p;
    uint32_t b = 0;
    if (code_ < bound) {
      range_ = bound;
    } else {
      code_ -= bound;
      range_ -= bound;
      b = 1;
    }
    int s = 0;
    while ((2u << s) <= m.n + 2) ++s;  // ⌊log2(n + 2)⌋
    if (b == 0) {
      m.p += (32768 - m.p) >> s;
    } else {
      m.p -= m.p >> s;
    }
    if (m.n < 62) ++m.n;
    normalize();
    return b;
  }
  uint32_t direct(int n) {
    uint32_t v = 0;
    for (int i = 0; i < n; ++i) {
      range_ >>= 1;
      const uint32_t b = code_ >= range_ ? 1 : 0;
      if (b) code_ -= range_;
      v = (v << 1) | b;
      normalize();
    }
    return v;
  }
  uint32_t value(Value& m) {  // §5.7
    if (bit(m.zero) == 0) return 0;
    int k = 0;
    while (k < 31 && bit(m.exp[k]) == 1) ++k;
    if (k == 0) return 1;
    if (k <= 5) {
      uint32_t node = 1;
      for (int i = 0; i < k; ++i) node = 2 * node + bit(m.tree[(1u << k) - k - 1 + node - 1]);
      return node;
    }
    uint32_t u = (1u << k) | (bit(m.top[k]) << (k - 1));
    return u | direct(k - 1);
  }
  int32_t svalue(Value& m) {
    const uint32_t u = value(m);
    return (u & 1) ? -static_cast<int32_t>((u + 1) / 2) : static_cast<int32_t>(u / 2);
  }
  [[nodiscard]] bool clean() const { return pos_ == in_.size() && code_ == 0; }

private:
  void normalize() {
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
  }
  uint32_t next() { return pos_ < in_.size() ? in_[pos_++] : 0; }
  const std::vector<uint8_t>& in_;
  size_t pos_ = 0;
  uint32_t code_ = 0, range_ = 0xFFFFFFFF;
};

int64_t spec_round(int64_t a, int64_t b) {  // §5.4: halves away from zero
  const int64_t m = (2 * (a < 0 ? -a : a) + b) / (2 * b);
  return a < 0 ? -m : m;
}

// §5.8 for one part over the whole id range, bounds (0, 0) – (10, 10) m at 60 Hz.
std::vector<AgentState> spec_decode(const std::vector<uint8_t>& body, const View* base,
                                    uint32_t dticks) {
  SpecBodyReader r(body);
  using V = SpecBodyReader::Value;
  SpecBodyReader::P add_follows[2], removed, held[2], same_attrs, attrs_changed, derived[2];
  V gap, kind, team, flags, dx[4], dy[4], dheading, vx, vy;
  bool prev_add = false, prev_held = false;
  AgentState prev;
  prev.kind = prev.team = prev.flags = 0;
  std::vector<AgentState> out;
  auto attrs = [&](AgentState& a) {
    a.kind = static_cast<uint8_t>(r.value(kind));
    a.team = static_cast<uint8_t>(r.value(team));
    a.flags = static_cast<uint8_t>(r.value(flags));
  };
  auto heading = [&](AgentState& a, const AgentState* b) {
    if ((a.flags & kFlagHeadingFree) == 0 && (a.vx != 0 || a.vy != 0)) {
      a.heading =
          r.bit(derived[b ? 1 : 0]) ? heading_of(a.vx, a.vy) : static_cast<uint16_t>(r.direct(10));
    } else if (b) {
      a.heading = static_cast<uint16_t>((b->heading + r.svalue(dheading)) & 1023);
    } else {
      a.heading = static_cast<uint16_t>(r.direct(10));
    }
  };
  size_t bi = 0;
  uint32_t next_id = 0;
  const size_t bn = base ? base->agents.size() : 0;
  for (;;) {
    if (r.bit(add_follows[prev_add ? 1 : 0]) == 1) {
      AgentState a;
      a.id = next_id + r.value(gap);
      if (r.bit(same_attrs) == 1) {
        a.kind = prev.kind;
        a.team = prev.team;
        a.flags = prev.flags;
      } else {
        attrs(a);
      }
      a.vx = static_cast<int16_t>(r.svalue(vx));
      a.vy = static_cast<int16_t>(r.svalue(vy));
      a.x = static_cast<uint16_t>(r.direct(10));  // x_bits = bit width of 1000
      a.y = static_cast<uint16_t>(r.direct(10));
      heading(a, nullptr);
      prev_add = true;
      prev = a;
      next_id = a.id + 1;
      out.push_back(a);
      continue;
    }
    if (bi == bn) break;
    const AgentState& b = base->agents[bi++];
    next_id = b.id + 1;
    if (r.bit(removed) == 1) {
      prev_add = false;
      continue;
    }
    prev_add = false;
    if (r.bit(held[prev_held ? 1 : 0]) == 1) {
      prev_held = true;
      prev = b;
      out.push_back(b);
      continue;
    }
    prev_held = false;
    AgentState a = b;
    if (r.bit(attrs_changed) == 1) attrs(a);
    auto coord = [&](uint16_t p, int16_t v, V* models) {
      const int64_t n = 2 * int64_t{v} * dticks;
      const int64_t q = spec_round(n, 60);
      const int64_t rem = n - q * 60;
      const bool rest = b.vx == 0 && b.vy == 0;
      const size_t k =
          rest ? 0 : 1 + static_cast<size_t>(std::min<int64_t>(6 * std::abs(rem) / 60, 2));
      const int32_t sign = !rest && rem < 0 ? -1 : 1;
      return static_cast<uint16_t>(std::clamp<int64_t>(p + q, 0, 65535) +
                                   sign * r.svalue(models[k]));
    };
    a.x = coord(b.x, b.vx, dx);
    a.y = coord(b.y, b.vy, dy);
    auto derive = [&](int16_t vb, int64_t d) {
      const int64_t m = spec_round(d * 60, 2 * int64_t{dticks});
      const int64_t A = (int64_t{dticks} * 30) * (int64_t{dticks} * 30), R = 3600;
      return static_cast<int16_t>(vb + spec_round((m - vb) * A, A + R));
    };
    a.vx = derive(b.vx, int64_t{a.x} - b.x);
    a.vy = derive(b.vy, int64_t{a.y} - b.y);
    heading(a, &b);
    prev = a;
    out.push_back(a);
  }
  EXPECT_TRUE(r.clean());
  return out;
}

TEST(Vectors, HelloFrame) {
  const auto bytes = from_hex(kHello);
  EXPECT_EQ(encode_frame(Hello{2, Role::Player, "ann", ""}), bytes);
  EXPECT_EQ(le(bytes, 0, 4), bytes.size() - 4);  // length of type + body
  EXPECT_EQ(bytes[4], 1);                        // type Hello
  EXPECT_EQ(le(bytes, 5, 2), 2u);                // version
  EXPECT_EQ(bytes[7], 1);                        // role player
  EXPECT_EQ(le(bytes, 8, 2), 3u);                // name length
  EXPECT_EQ(std::string(bytes.begin() + 10, bytes.begin() + 13), "ann");
  EXPECT_EQ(le(bytes, 13, 2), 0u);  // credentials: empty
}

TEST(Vectors, RejectFrame) {
  const std::string text = "protocol version 1 not supported; this server speaks 2";
  const auto bytes = from_hex(kReject);
  EXPECT_EQ(encode_frame(Reject{RejectCode::VersionMismatch, text}), bytes);
  EXPECT_EQ(bytes[4], 3);  // type Reject
  EXPECT_EQ(bytes[5], 0);  // code VersionMismatch
  EXPECT_EQ(le(bytes, 6, 2), text.size());
  EXPECT_EQ(std::string(bytes.begin() + 8, bytes.end()), text);
}

float f32_at(const std::vector<uint8_t>& b, size_t at) {
  const auto bits = static_cast<uint32_t>(le(b, at, 4));
  float f = 0;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

TEST(Vectors, TrackSetFrame) {
  const auto bytes = from_hex(kTrackSet);
  const TrackSet t{
      "cam", 3, 1700000000000000ull, {{7, TrackState::Confirmed, 1.5f, 2, 0.5f, -0.25f}}};
  EXPECT_EQ(encode_frame(t), bytes);
  EXPECT_EQ(le(bytes, 0, 4), bytes.size() - 4);
  EXPECT_EQ(bytes[4], 9);          // type TrackSet
  EXPECT_EQ(le(bytes, 5, 2), 3u);  // camera length
  EXPECT_EQ(std::string(bytes.begin() + 7, bytes.begin() + 10), "cam");
  EXPECT_EQ(le(bytes, 10, 4), 3u);                   // sequence
  EXPECT_EQ(le(bytes, 14, 8), 1700000000000000ull);  // capture time
  EXPECT_EQ(le(bytes, 22, 2), 1u);                   // count
  EXPECT_EQ(le(bytes, 24, 4), 7u);                   // id
  EXPECT_EQ(bytes[28], 1);                           // confirmed
  EXPECT_EQ(f32_at(bytes, 29), 1.5f);
  EXPECT_EQ(f32_at(bytes, 33), 2.0f);
  EXPECT_EQ(f32_at(bytes, 37), 0.5f);
  EXPECT_EQ(f32_at(bytes, 41), -0.25f);
  EXPECT_EQ(bytes.size(), 45u);
  const auto back = decode_message(std::span(bytes).subspan(4));
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(std::get<TrackSet>(*back), t);
}

TEST(Vectors, OperatorCommandFrame) {
  const auto bytes = from_hex(kDespawnArea);
  OperatorCommand c{1, OperatorOp::DespawnArea, 0, 2, 3, ""};
  c.radius = 1.5f;
  EXPECT_EQ(encode_frame(c), bytes);
  EXPECT_EQ(bytes[4], 5);           // type OperatorCommand
  EXPECT_EQ(le(bytes, 5, 4), 1u);   // request id
  EXPECT_EQ(bytes[9], 7);           // op DespawnArea
  EXPECT_EQ(le(bytes, 10, 4), 0u);  // arg
  EXPECT_EQ(f32_at(bytes, 14), 2.0f);
  EXPECT_EQ(f32_at(bytes, 18), 3.0f);
  EXPECT_EQ(f32_at(bytes, 22), 1.5f);  // radius
  EXPECT_EQ(f32_at(bytes, 26), 0.0f);  // value
  EXPECT_EQ(le(bytes, 30, 2), 0u);     // text: empty
  EXPECT_EQ(bytes.size(), 32u);
}

TEST(Vectors, RelearnBackgroundFrame) {
  const auto bytes = from_hex(kRelearn);
  const OperatorCommand c{2, OperatorOp::RelearnBackground, 0, 0, 0, "floor"};
  EXPECT_EQ(encode_frame(c), bytes);
  EXPECT_EQ(le(bytes, 0, 4), bytes.size() - 4);
  EXPECT_EQ(bytes[4], 5);           // type OperatorCommand
  EXPECT_EQ(le(bytes, 5, 4), 2u);   // request id
  EXPECT_EQ(bytes[9], 10);          // op RelearnBackground
  EXPECT_EQ(le(bytes, 30, 2), 5u);  // text: the camera's name
  EXPECT_EQ(std::string(bytes.begin() + 32, bytes.end()), "floor");
  EXPECT_EQ(bytes.size(), 37u);
  const auto back = decode_message(std::span(bytes).subspan(4));
  ASSERT_TRUE(back.has_value());
  const auto& got = std::get<OperatorCommand>(*back);
  EXPECT_EQ(got.op, OperatorOp::RelearnBackground);
  EXPECT_EQ(got.request_id, 2u);
  EXPECT_EQ(got.text, "floor");
}

TEST(Vectors, ClientUpdateDatagram) {
  ClientUpdate u;
  u.has_ack = true;
  u.ack = 5;
  u.ack_bits = 3;
  u.input = ClientInput{100, -200, 1};
  const auto bytes = from_hex(kUpdate);
  EXPECT_EQ(write_client_update(vector_key(), 7, 1, u), bytes);
  EXPECT_EQ(bytes[0], 5);                // type ClientUpdate
  EXPECT_EQ(le(bytes, 1, 4), 7u);        // session
  EXPECT_EQ(le(bytes, 5, 8), 1u);        // packet number
  EXPECT_EQ(bytes[13], 0x03);            // flags: ack | input
  EXPECT_EQ(le(bytes, 14, 2), 5u);       // ack
  EXPECT_EQ(le(bytes, 16, 4), 3u);       // ack bits
  EXPECT_EQ(le(bytes, 20, 2), 100u);     // move_x
  EXPECT_EQ(le(bytes, 22, 2), 0xFF38u);  // move_y = -200
  EXPECT_EQ(bytes[24], 1);               // buttons
  EXPECT_EQ(bytes.size(), 25u + kMacBytes);
  // The MAC: keyed BLAKE2b-128 of everything before it (libsodium crypto_generichash).
  const Mac mac = packet_mac(vector_key(), std::span(bytes).first(25));
  EXPECT_TRUE(std::equal(mac.begin(), mac.end(), bytes.begin() + 25));
}

TEST(Vectors, SnapshotPacketHeader) {
  const auto bytes = from_hex(kSnapshotHeader);
  const auto h = write_snapshot_header(SnapshotPacketHeader{7, 2, 10, 8, 1});
  EXPECT_EQ(std::vector<uint8_t>(h.begin(), h.end()), bytes);
  EXPECT_EQ(bytes[0], 4);            // type Snapshot
  EXPECT_EQ(le(bytes, 1, 4), 7u);    // session
  EXPECT_EQ(le(bytes, 5, 8), 2u);    // packet number
  EXPECT_EQ(le(bytes, 13, 2), 10u);  // seq
  EXPECT_EQ(le(bytes, 15, 2), 8u);   // baseline seq
  EXPECT_EQ(le(bytes, 17, 8), 1u);   // newest client packet seen
}

void check_part_header(const std::vector<uint8_t>& b, uint32_t tick, uint32_t baseline_tick,
                       uint64_t time_us) {
  EXPECT_EQ(le(b, 0, 4), tick);
  EXPECT_EQ(le(b, 4, 4), baseline_tick);
  EXPECT_EQ(le(b, 8, 8), time_us);
  EXPECT_EQ(b[16], 0);  // index
  EXPECT_EQ(b[17], 1);  // count
  EXPECT_EQ(le(b, 18, 4), 0u);
  EXPECT_EQ(le(b, 22, 4), 0xFFFFFFFFu);
}

TEST(Vectors, FullSnapshotPart) {
  const auto bytes = from_hex(kFull);
  const auto enc = encode_snapshot(kQ, nullptr, vector_baseline(), 1700000000000000ull);
  ASSERT_EQ(enc.parts.size(), 1u);
  EXPECT_EQ(enc.parts[0], bytes);
  check_part_header(bytes, 100, kNoTick, 1700000000000000ull);
  auto d = decode_part(kQ, nullptr, bytes);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->agents, vector_baseline().agents);
  EXPECT_EQ(spec_decode(std::vector<uint8_t>(bytes.begin() + 26, bytes.end()), nullptr, 0),
            vector_baseline().agents);
}

TEST(Vectors, DeltaSnapshotPart) {
  const View base = vector_baseline();
  const auto bytes = from_hex(kDelta);
  const auto enc = encode_snapshot(kQ, &base, vector_target(), 1700000000033333ull);
  ASSERT_EQ(enc.parts.size(), 1u);
  EXPECT_EQ(enc.parts[0], bytes);
  check_part_header(bytes, 102, 100, 1700000000033333ull);
  // What SPEC.md §9.6 says it decodes to.
  std::vector<AgentState> want = vector_target().agents;
  want[0].vx = 47;  // 50 + round((15 · 3 − 50) / 2)
  want[0].vy = 8;   // round(15 / 2)
  want[0].heading = heading_of(47, 8);
  EXPECT_EQ(want[0].heading, 27);
  EXPECT_EQ(enc.view->agents, want);
  auto d = decode_part(kQ, &base, bytes);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->agents, want);
  EXPECT_EQ(spec_decode(std::vector<uint8_t>(bytes.begin() + 26, bytes.end()), &base, 2), want);
}

// Beyond the vectors: the spec-only reader agrees with the codec on random one-part deltas
// (both signs of the remainder, agents at rest, removals, adds, held agents, headings of every
// kind) and on their full snapshots.
TEST(Vectors, SpecReaderAgreesWithTheCodecOnRandomParts) {
  std::mt19937 g(41);
  auto u = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); };
  for (int round = 0; round < 50; ++round) {
    View base;
    base.tick = 1000;
    for (uint32_t id = 1; id <= 60; ++id) {
      if (u(0, 3) == 0) continue;
      AgentState a;
      a.id = id;
      a.x = static_cast<uint16_t>(u(100, 900));
      a.y = static_cast<uint16_t>(u(100, 900));
      if (u(0, 4) != 0) {
        a.vx = static_cast<int16_t>(u(-80, 80));
        a.vy = static_cast<int16_t>(u(-80, 80));
      }
      a.flags = static_cast<uint8_t>(u(0, 5) == 0 ? kFlagHeadingFree : 0);
      if (u(0, 4) == 0) a.flags |= kFlagGhost;  // flags up to 15 (SPEC.md §5.8 ATTRS)
      a.heading = (a.vx || a.vy) && !(a.flags & kFlagHeadingFree)
                      ? heading_of(a.vx, a.vy)
                      : static_cast<uint16_t>(u(0, 1023));
      a.kind = static_cast<uint8_t>(u(0, 2));
      a.team = static_cast<uint8_t>(u(0, 3));
      base.agents.push_back(a);
    }
    const auto dticks = static_cast<uint32_t>(u(1, 6));
    View target;
    target.tick = base.tick + dticks;
    for (const AgentState& b : base.agents) {
      if (u(0, 9) == 0) continue;  // removed
      AgentState a = b;
      if (u(0, 5) != 0) {  // else held
        a.x = static_cast<uint16_t>(predict_position(b.x, b.vx, dticks, 60) + u(-2, 2));
        a.y = static_cast<uint16_t>(predict_position(b.y, b.vy, dticks, 60) + u(-2, 2));
        a.vx = static_cast<int16_t>(b.vx + u(-10, 10));
        a.vy = static_cast<int16_t>(b.vy + u(-10, 10));
        a.heading = static_cast<uint16_t>((b.heading + u(-200, 200)) & 1023);
        if (u(0, 20) == 0) a.team = static_cast<uint8_t>(u(0, 3));
      }
      target.agents.push_back(a);
    }
    for (uint32_t id = 61; id <= 64; ++id) {
      AgentState a;
      a.id = id + static_cast<uint32_t>(u(0, 3)) * 10;
      a.x = static_cast<uint16_t>(u(0, 1000));
      a.y = static_cast<uint16_t>(u(0, 1000));
      a.vx = static_cast<int16_t>(u(-5, 5));
      a.heading = static_cast<uint16_t>(u(0, 1023));
      if (target.agents.back().id < a.id) target.agents.push_back(a);
    }
    const auto enc = encode_snapshot(kQ, &base, target, 0, EncodeOptions{100000});
    ASSERT_EQ(enc.parts.size(), 1u);
    const std::vector<uint8_t> body(enc.parts[0].begin() + 26, enc.parts[0].end());
    EXPECT_EQ(spec_decode(body, &base, dticks), enc.view->agents) << round;
    const auto full = encode_snapshot(kQ, nullptr, target, 0, EncodeOptions{100000});
    EXPECT_EQ(spec_decode(std::vector<uint8_t>(full.parts[0].begin() + 26, full.parts[0].end()),
                          nullptr, 0),
              target.agents);
  }
}

TEST(Vectors, EmptySnapshotPart) {
  View e;
  e.tick = 7;
  const auto bytes = from_hex(kEmpty);
  EXPECT_EQ(encode_snapshot(kQ, nullptr, e, 0).parts.at(0), bytes);
  check_part_header(bytes, 7, kNoTick, 0);
  // Body: the single end-of-part bit 0 at probability 1/2, flushed: four zero bytes.
  EXPECT_EQ(std::vector<uint8_t>(bytes.begin() + 26, bytes.end()), std::vector<uint8_t>(4, 0));
}

}  // namespace
}  // namespace throng::protocol
