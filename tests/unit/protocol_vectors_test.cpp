// The test vectors of protocol/SPEC.md §9, byte for byte. Each vector is checked two ways: the
// encoder must produce exactly these bytes, and a reader written here from the spec alone (not
// the codec's own decoder) must find the fields the spec says. A change that breaks one of
// these breaks every peer built from the spec: bump kProtocolVersion and update SPEC.md.

#include <gtest/gtest.h>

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
constexpr std::string_view kHello = "0b000000010100010300616e6e0000";
// SPEC.md §9.2
constexpr std::string_view kReject =
    "3a0000000300360070726f746f636f6c2076657273696f6e2032206e6f7420737570706f727465643b2074686973"
    "2073657276657220737065616b732031";
// SPEC.md §9.3
constexpr std::string_view kUpdate =
    "0507000000010000000000000003050003000000640038ff01ed80f1b4e8c547662a8124fd606da131";
// SPEC.md §9.4
constexpr std::string_view kSnapshotHeader = "040700000002000000000000000a0008000100000000000000";
// SPEC.md §9.5 – 9.7
constexpr std::string_view kFull =
    "64000000ffffffff00401e18240a0600000100000000ffffffffc4fe8cfa1f593c7aea0e6a863f0000";
constexpr std::string_view kDelta =
    "660000006400000035c21e18240a0600000100000000ffffffff0c49febe3b41ac1b2b6000";
constexpr std::string_view kEmpty = "07000000ffffffff0000000000000000000100000000ffffffff00000000";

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
  m1.x = 502;
  m1.vx = 51;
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

TEST(Vectors, HelloFrame) {
  const auto bytes = from_hex(kHello);
  EXPECT_EQ(encode_frame(Hello{1, Role::Player, "ann", ""}), bytes);
  EXPECT_EQ(le(bytes, 0, 4), bytes.size() - 4);  // length of type + body
  EXPECT_EQ(bytes[4], 1);                        // type Hello
  EXPECT_EQ(le(bytes, 5, 2), 1u);                // version
  EXPECT_EQ(bytes[7], 1);                        // role player
  EXPECT_EQ(le(bytes, 8, 2), 3u);                // name length
  EXPECT_EQ(std::string(bytes.begin() + 10, bytes.begin() + 13), "ann");
  EXPECT_EQ(le(bytes, 13, 2), 0u);  // credentials: empty
}

TEST(Vectors, RejectFrame) {
  const std::string text = "protocol version 2 not supported; this server speaks 1";
  const auto bytes = from_hex(kReject);
  EXPECT_EQ(encode_frame(Reject{RejectCode::VersionMismatch, text}), bytes);
  EXPECT_EQ(bytes[4], 3);  // type Reject
  EXPECT_EQ(bytes[5], 0);  // code VersionMismatch
  EXPECT_EQ(le(bytes, 6, 2), text.size());
  EXPECT_EQ(std::string(bytes.begin() + 8, bytes.end()), text);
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
}

TEST(Vectors, DeltaSnapshotPart) {
  const View base = vector_baseline();
  const auto bytes = from_hex(kDelta);
  const auto enc = encode_snapshot(kQ, &base, vector_target(), 1700000000033333ull);
  ASSERT_EQ(enc.parts.size(), 1u);
  EXPECT_EQ(enc.parts[0], bytes);
  check_part_header(bytes, 102, 100, 1700000000033333ull);
  auto d = decode_part(kQ, &base, bytes);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->agents, vector_target().agents);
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
