// TUIO input, pure parts: the strict OSC reader (server/tuio osc_reader.hpp) reads what liblo
// writes, every argument type, and refuses each broken rule with its reason; the input
// decoder (input.hpp) turns liblo-built /tuio/2Dcur bundles into cursors on the floor through
// the floor transform, and drops (and counts) every kind of bad bundle whole.

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <lo/lo.h>

#include <gtest/gtest.h>

#include "throng/tuio/input.hpp"
#include "throng/tuio/osc_reader.hpp"

namespace {

namespace tuio = throng::tuio;
using tuio::InputDrop;
using tuio::OscError;

std::vector<uint8_t> serialise(lo_message m) {
  size_t size = 0;
  void* raw = lo_message_serialise(m, "/x", nullptr, &size);
  std::vector<uint8_t> out(static_cast<uint8_t*>(raw), static_cast<uint8_t*>(raw) + size);
  std::free(raw);
  return out;
}

// A liblo bundle, freed with its messages.
class Bundle {
public:
  Bundle() : b_(lo_bundle_new(LO_TT_IMMEDIATE)) {}
  ~Bundle() { lo_bundle_free_recursive(b_); }
  Bundle(const Bundle&) = delete;
  Bundle& operator=(const Bundle&) = delete;
  lo_message add(const char* path = "/tuio/2Dcur") {
    lo_message m = lo_message_new();
    lo_bundle_add_message(b_, path, m);
    return m;
  }
  std::vector<uint8_t> bytes() const {
    size_t size = 0;
    void* raw = lo_bundle_serialise(b_, nullptr, &size);
    std::vector<uint8_t> out(static_cast<uint8_t*>(raw), static_cast<uint8_t*>(raw) + size);
    std::free(raw);
    return out;
  }

private:
  lo_bundle b_;
};

struct Cur {
  int32_t id;
  float u, v, du = 0, dv = 0;
};

// source (when given), alive, set per cursor, fseq.
std::vector<uint8_t> cur_bundle(const std::vector<Cur>& cursors, int32_t fseq,
                                const char* source = "tracker@10.0.0.5") {
  Bundle b;
  if (source != nullptr) lo_message_add(b.add(), "ss", "source", source);
  lo_message alive = b.add();
  lo_message_add_string(alive, "alive");
  for (const Cur& c : cursors) lo_message_add_int32(alive, c.id);
  for (const Cur& c : cursors) {
    lo_message_add(b.add(), "sifffff", "set", c.id, c.u, c.v, c.du, c.dv, 0.0f);
  }
  lo_message_add(b.add(), "si", "fseq", fseq);
  return b.bytes();
}

TEST(OscReader, ReadsWhatLibloWritesEveryType) {
  lo_message m = lo_message_new();
  const uint8_t blob_bytes[5] = {1, 2, 3, 4, 5};
  lo_blob blob = lo_blob_new(5, blob_bytes);
  lo_timetag tt{7, 9};
  lo_message_add(m, "ifsSchdtTFNI", 42, 1.5f, "hello", "sym", 'x', int64_t{-3}, 2.25, tt);
  lo_message_add_blob(m, blob);
  lo_message_add_midi(m, std::array<uint8_t, 4>{1, 2, 3, 4}.data());
  const std::vector<uint8_t> bytes = serialise(m);
  lo_message_free(m);
  lo_blob_free(blob);

  tuio::OscPacket p;
  ASSERT_EQ(tuio::read_packet(bytes, p), OscError::None);
  ASSERT_EQ(p.messages.size(), 1u);
  const auto& msg = p.messages[0];
  EXPECT_EQ(msg.address, "/x");
  EXPECT_EQ(msg.types, "ifsSchdtTFNIbm");
  EXPECT_EQ(p.arg(msg, 0).i, 42);
  EXPECT_EQ(p.arg(msg, 1).f, 1.5f);
  EXPECT_EQ(p.arg(msg, 2).s, "hello");
  EXPECT_EQ(p.arg(msg, 3).s, "sym");
  EXPECT_EQ(p.arg(msg, 4).i, 'x');
  EXPECT_EQ(static_cast<int64_t>(p.arg(msg, 5).t), -3);
  double d = 0;
  std::memcpy(&d, &p.arg(msg, 6).t, sizeof d);
  EXPECT_EQ(d, 2.25);
  EXPECT_EQ(p.arg(msg, 7).t, (uint64_t{7} << 32) | 9);
  ASSERT_EQ(p.arg(msg, 12).blob.size(), 5u);
  EXPECT_EQ(p.arg(msg, 12).blob[4], 5);
  EXPECT_EQ(p.arg(msg, 13).i, 0x01020304);
  EXPECT_FALSE(p.bundle);
}

TEST(OscReader, ReadsNestedBundlesInOrder) {
  lo_bundle outer = lo_bundle_new(lo_timetag{1, 2});
  lo_bundle inner = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message a = lo_message_new(), b = lo_message_new(), c = lo_message_new();
  lo_message_add_int32(a, 1);
  lo_message_add_int32(b, 2);
  lo_message_add_int32(c, 3);
  lo_bundle_add_message(outer, "/a", a);
  lo_bundle_add_message(inner, "/b", b);
  lo_bundle_add_bundle(outer, inner);
  lo_bundle_add_message(outer, "/c", c);
  size_t size = 0;
  void* raw = lo_bundle_serialise(outer, nullptr, &size);
  const std::vector<uint8_t> bytes(static_cast<uint8_t*>(raw), static_cast<uint8_t*>(raw) + size);
  std::free(raw);
  lo_bundle_free_recursive(outer);

  tuio::OscPacket p;
  ASSERT_EQ(tuio::read_packet(bytes, p), OscError::None);
  EXPECT_TRUE(p.bundle);
  EXPECT_EQ(p.time_tag, (uint64_t{1} << 32) | 2);
  ASSERT_EQ(p.messages.size(), 3u);
  EXPECT_EQ(p.messages[0].address, "/a");
  EXPECT_EQ(p.messages[1].address, "/b");
  EXPECT_EQ(p.messages[2].address, "/c");
  EXPECT_EQ(p.arg(p.messages[2], 0).i, 3);
}

// A well-formed message, broken one byte at a time: each rule is its own reason.
TEST(OscReader, RefusesEachBrokenRule) {
  lo_message m = lo_message_new();
  lo_message_add(m, "is", 5, "abc");
  const std::vector<uint8_t> good = serialise(m);  // "/x\0\0" ",is\0" i32 "abc\0"
  lo_message_free(m);
  ASSERT_EQ(good.size(), 16u);
  tuio::OscPacket p;
  ASSERT_EQ(tuio::read_packet(good, p), OscError::None);

  auto with = [&](size_t at, uint8_t value) {
    auto b = good;
    b[at] = value;
    return tuio::read_packet(b, p);
  };
  EXPECT_EQ(with(0, 'x'), OscError::Address);    // no leading '/'
  EXPECT_EQ(with(3, 'y'), OscError::String);     // padding not NUL
  EXPECT_EQ(with(4, 'i'), OscError::TypeTags);   // no ','
  EXPECT_EQ(with(6, 'Z'), OscError::TypeTags);   // unknown type
  EXPECT_EQ(with(6, '['), OscError::TypeTags);   // arrays are refused
  EXPECT_EQ(with(6, 'f'), OscError::None);       // still valid: a float
  EXPECT_EQ(with(15, 'd'), OscError::Argument);  // the string runs off the end
  auto shorter = good;
  shorter.resize(12);
  EXPECT_EQ(tuio::read_packet(shorter, p), OscError::Argument);  // the string is missing
  shorter.resize(10);
  EXPECT_EQ(tuio::read_packet(shorter, p), OscError::Size);
  auto longer = good;
  longer.insert(longer.end(), 4, 0);
  EXPECT_EQ(tuio::read_packet(longer, p), OscError::Argument);  // bytes left over
  EXPECT_TRUE(p.messages.empty());
  EXPECT_EQ(tuio::read_packet({}, p), OscError::Size);

  // A bundle whose element size points past the end, or is not a multiple of 4.
  std::vector<uint8_t> bundle = cur_bundle({{1, 0.5f, 0.5f}}, 1);
  ASSERT_EQ(tuio::read_packet(bundle, p), OscError::None);
  auto broken = bundle;
  broken[16 + 3] = 0xff;
  EXPECT_EQ(tuio::read_packet(broken, p), OscError::Bundle);
  broken = bundle;
  broken[16 + 3] += 1;
  EXPECT_EQ(tuio::read_packet(broken, p), OscError::Bundle);
  broken = bundle;
  broken[1] = 'B';
  EXPECT_EQ(tuio::read_packet(broken, p), OscError::Bundle);  // "#Bundle" is no bundle

  // Bundles nested deeper than the limit.
  std::vector<uint8_t> nested = good;
  for (size_t depth = 0; depth <= tuio::kMaxBundleDepth; ++depth) {
    std::vector<uint8_t> outer = {'#', 'b', 'u', 'n', 'd', 'l', 'e', 0, 0, 0, 0, 0, 0, 0, 0, 1};
    const auto n = static_cast<uint32_t>(nested.size());
    outer.insert(outer.end(), {static_cast<uint8_t>(n >> 24), static_cast<uint8_t>(n >> 16),
                               static_cast<uint8_t>(n >> 8), static_cast<uint8_t>(n)});
    outer.insert(outer.end(), nested.begin(), nested.end());
    nested = outer;
    EXPECT_EQ(tuio::read_packet(nested, p),
              depth < tuio::kMaxBundleDepth ? OscError::None : OscError::Depth)
        << depth;
  }
}

tuio::InputConfig scene_input() {
  tuio::InputConfig c;
  // The default: the unit square onto 40 × 20 m from (-20, -10), y flipped.
  c.transform = tuio::FloorTransform::rectangle(-20, -10, 40, 20, 0, true);
  return c;
}

TEST(TuioInput, CursorsLandOnTheFloorAndLeaveWithAlive) {
  tuio::InputDecoder d(scene_input());
  ASSERT_FALSE(
      d.receive("10.0.0.5:4000", cur_bundle({{7, 0.25f, 0.25f, 0.1f, 0.05f}, {9, 1, 1}}, 1), 1.0));
  ASSERT_EQ(d.sources().size(), 1u);
  const tuio::InputSource& s = d.sources().begin()->second;
  EXPECT_EQ(s.name, "tuio:10.0.0.5:4000/tracker@10.0.0.5");
  EXPECT_EQ(s.sequence, 1u);
  EXPECT_EQ(s.received_s, 1.0);
  ASSERT_EQ(s.cursors.size(), 2u);
  EXPECT_EQ(s.cursors[0].id, 7u);
  EXPECT_FLOAT_EQ(s.cursors[0].x, -10.0f);  // -20 + 0.25 * 40
  EXPECT_FLOAT_EQ(s.cursors[0].y, 5.0f);    // -10 + (1 - 0.25) * 20
  EXPECT_FLOAT_EQ(s.cursors[0].vx, 4.0f);   // 0.1 * 40
  EXPECT_FLOAT_EQ(s.cursors[0].vy, -1.0f);  // -0.05 * 20: TUIO's y is down
  EXPECT_FLOAT_EQ(s.cursors[1].x, 20.0f);
  EXPECT_FLOAT_EQ(s.cursors[1].y, -10.0f);

  // Cursor 9 leaves; 7 stays where its last set put it (no set this time).
  Bundle b;
  lo_message_add(b.add(), "ss", "source", "tracker@10.0.0.5");
  lo_message_add(b.add(), "si", "alive", 7);
  lo_message_add(b.add(), "si", "fseq", 2);
  ASSERT_FALSE(d.receive("10.0.0.5:4000", b.bytes(), 1.1));
  ASSERT_EQ(s.cursors.size(), 1u);
  EXPECT_EQ(s.cursors[0].id, 7u);
  EXPECT_FLOAT_EQ(s.cursors[0].x, -10.0f);
  EXPECT_EQ(s.sequence, 2u);
  EXPECT_EQ(d.counters().bundles, 2u);

  // A speed that is a float but no floor speed (beyond float once scaled): not placed.
  ASSERT_FALSE(d.receive("10.0.0.5:4000", cur_bundle({{7, 0.25f, 0.25f, -1.7e38f, 0.0f}}, 3), 1.1));
  EXPECT_TRUE(s.cursors.empty());
  ASSERT_FALSE(d.receive("10.0.0.5:4000", cur_bundle({{7, 0.25f, 0.25f}}, 4), 1.1));
  ASSERT_EQ(s.cursors.size(), 1u);

  // The same source name from another port is another source.
  ASSERT_FALSE(d.receive("10.0.0.5:4001", cur_bundle({{1, 0.5f, 0.5f}}, 1), 1.2));
  EXPECT_EQ(d.sources().size(), 2u);
  EXPECT_EQ(d.cursor_count(), 2u);
  // A TUIO 1.0 sender names no source: that is a source of its own too.
  Bundle unnamed;
  lo_message_add(unnamed.add(), "si", "alive", 3);
  lo_message_add(unnamed.add(), "sifffff", "set", 3, 0.5f, 0.5f, 0.f, 0.f, 0.f);
  lo_message_add(unnamed.add(), "si", "fseq", 1);
  ASSERT_FALSE(d.receive("10.0.0.5:4000", unnamed.bytes(), 1.3));
  EXPECT_EQ(d.sources().count("tuio:10.0.0.5:4000/"), 1u);
  EXPECT_EQ(d.sources().size(), 3u);
  d.forget_older_than(61.15, 60.0);  // the first went quiet at 1.1 s
  ASSERT_EQ(d.sources().size(), 2u);
  EXPECT_EQ(d.sources().count("tuio:10.0.0.5:4001/tracker@10.0.0.5"), 1u);
}

TEST(TuioInput, RotatedRectangleAndHomography) {
  // A quarter turn about the origin: u along +y, v (flipped) along −x.
  const auto r = tuio::FloorTransform::rectangle(1, 2, 10, 4, std::numbers::pi / 2, true);
  double x = 0, y = 0;
  ASSERT_TRUE(r.map(1.0, 1.0, x, y));  // (10, 0) turned → (0, 10)
  EXPECT_NEAR(x, 1.0, 1e-9);
  EXPECT_NEAR(y, 12.0, 1e-9);
  ASSERT_TRUE(r.map(0.0, 0.0, x, y));  // (0, 4) turned → (−4, 0)
  EXPECT_NEAR(x, -3.0, 1e-9);
  EXPECT_NEAR(y, 2.0, 1e-9);

  // A projective map: the velocity is the Jacobian's, checked against finite differences.
  auto h = tuio::FloorTransform::homography({3, 0.2, 1, 0.1, 2, -1, 0.05, 0.02, 1});
  ASSERT_TRUE(h.ok());
  double vx = 0, vy = 0, x1 = 0, y1 = 0;
  ASSERT_TRUE(h->map_velocity(0.3, 0.6, 0.2, -0.1, vx, vy));
  ASSERT_TRUE(h->map(0.3, 0.6, x, y));
  ASSERT_TRUE(h->map(0.3 + 0.2e-6, 0.6 - 0.1e-6, x1, y1));
  EXPECT_NEAR(vx, (x1 - x) / 1e-6, 1e-4);
  EXPECT_NEAR(vy, (y1 - y) / 1e-6, 1e-4);
  EXPECT_FALSE(tuio::FloorTransform::homography({1, 2, 3, 2, 4, 6, 0, 0, 1}).ok());  // singular
  EXPECT_FALSE(tuio::FloorTransform::homography({1, 0, NAN, 0, 1, 0, 0, 0, 1}).ok());
}

TEST(TuioInput, BadBundlesAreDroppedWholeAndCounted) {
  tuio::InputDecoder d(scene_input());
  const std::string from = "127.0.0.1:5000";
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.5f, 0.5f}}, 10), 0.0));

  auto expect_drop = [&](const std::vector<uint8_t>& bytes, InputDrop why) {
    const auto before = d.sources().begin()->second.cursors;
    const auto got = d.receive(from, bytes, 0.1);
    ASSERT_TRUE(got.has_value()) << tuio::input_drop_name(why);
    EXPECT_EQ(*got, why) << tuio::input_drop_name(*got) << " for " << tuio::input_drop_name(why);
    // Nothing of a dropped bundle is applied.
    ASSERT_EQ(d.sources().begin()->second.cursors.size(), before.size());
    EXPECT_EQ(d.sources().begin()->second.cursors[0].x, before[0].x);
  };
  auto good = cur_bundle({{1, 0.1f, 0.1f}, {2, 0.2f, 0.2f}}, 11);
  auto truncated = good;
  truncated.resize(truncated.size() - 4);
  expect_drop(truncated, InputDrop::Malformed);
  {
    lo_message m = lo_message_new();
    lo_message_add(m, "si", "fseq", 12);
    expect_drop(serialise(m), InputDrop::NotBundle);
    lo_message_free(m);
  }
  {
    Bundle b;
    lo_message_add(b.add(), "si", "alive", 1);
    lo_message_add(b.add("/tuio/2Dobj"), "si", "fseq", 12);
    expect_drop(b.bytes(), InputDrop::UnknownProfile);
  }
  {
    Bundle b;
    lo_message_add(b.add(), "si", "alive", 1);
    lo_message_add(b.add(), "sidffff", "set", 1, 0.5, 0.5f, 0.f, 0.f, 0.f);  // a double
    lo_message_add(b.add(), "si", "fseq", 12);
    expect_drop(b.bytes(), InputDrop::WrongTypes);
  }
  {
    Bundle b;
    lo_message_add(b.add(), "sf", "alive", 1.0f);
    lo_message_add(b.add(), "si", "fseq", 12);
    expect_drop(b.bytes(), InputDrop::WrongTypes);
  }
  {
    Bundle b;
    lo_message_add(b.add(), "si", "alive", 1);
    expect_drop(b.bytes(), InputDrop::Incomplete);  // no fseq
  }
  {
    Bundle b;
    lo_message_add(b.add(), "si", "alive", 1);
    lo_message_add(b.add(), "sifffff", "set", 1, NAN, 0.5f, 0.f, 0.f, 0.f);
    lo_message_add(b.add(), "si", "fseq", 12);
    expect_drop(b.bytes(), InputDrop::BadValue);
  }
  expect_drop(cur_bundle({{1, 0.9f, 0.9f}}, 9), InputDrop::Fseq);  // late by one
  expect_drop(cur_bundle({{1, 0.9f, 0.9f}}, 5), InputDrop::Fseq);  // late
  {
    std::vector<Cur> many;
    for (int32_t i = 0; i < 257; ++i) many.push_back({i, 0.5f, 0.5f});
    expect_drop(cur_bundle(many, 12), InputDrop::TooManyCursors);
  }
  const auto& c = d.counters();
  EXPECT_EQ(c.bundles, 1u);
  for (size_t k = 0; k < tuio::kInputDropCount; ++k) {
    const auto why = static_cast<InputDrop>(k);
    const uint64_t expected = why == InputDrop::WrongTypes || why == InputDrop::Fseq ? 2
                              : why == InputDrop::TooManySources                     ? 0
                                                                                     : 1;
    EXPECT_EQ(c.drops[k], expected) << tuio::input_drop_name(why);
  }

  // As the reference clients: an equal fseq is taken (the same frame again), and 0 and below
  // (−1: "redundant") are unordered: taken, and they do not move the last fseq (10).
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 10), 0.2));
  EXPECT_EQ(d.sources().begin()->second.sequence, 2u);
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, -1), 0.2));
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 0), 0.2));
  EXPECT_EQ(d.sources().begin()->second.sequence, 4u);
  EXPECT_EQ(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 9), 0.2), InputDrop::Fseq);
  // A source that has only sent unordered bundles takes any fseq.
  {
    tuio::InputDecoder fresh(scene_input());
    ASSERT_FALSE(fresh.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 0), 0.2));
    ASSERT_FALSE(fresh.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 50), 0.2));
    EXPECT_EQ(fresh.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 49), 0.2), InputDrop::Fseq);
  }
  // A jump back by more than 100 is a restart: new people.
  ASSERT_FALSE(d.receive(from, cur_bundle({{4, 0.3f, 0.3f}}, 11), 0.3));
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 200), 0.4));
  ASSERT_FALSE(d.receive(from, cur_bundle({{1, 0.3f, 0.3f}}, 2), 0.5));
  EXPECT_EQ(d.sources().begin()->second.sequence, 1u);  // a decrease: fusion's restart

  // Sources are capped.
  tuio::InputConfig small = scene_input();
  small.max_sources = 2;
  tuio::InputDecoder capped(small);
  EXPECT_FALSE(capped.receive("a:1", cur_bundle({}, 1), 0));
  EXPECT_FALSE(capped.receive("a:2", cur_bundle({}, 1), 0));
  EXPECT_EQ(capped.receive("a:3", cur_bundle({}, 1), 0), InputDrop::TooManySources);
  EXPECT_EQ(capped.receive("a:1", cur_bundle({}, 2, "other"), 0), InputDrop::TooManySources);
}

// What a bundle costs the reader thread (docs/tuio.md quotes it): 60 cursors, all moving.
TEST(TuioInput, DecodingCost) {
  std::vector<std::vector<uint8_t>> bundles;
  for (int32_t f = 1; f <= 600; ++f) {
    std::vector<Cur> cursors;
    for (int32_t i = 0; i < 60; ++i) {
      cursors.push_back(
          {i, 0.01f * static_cast<float>(i) + 0.0001f * static_cast<float>(f), 0.5f, 0.01f, 0.0f});
    }
    bundles.push_back(cur_bundle(cursors, f));
  }
  tuio::InputDecoder d(scene_input());
  const auto start = std::chrono::steady_clock::now();
  for (const auto& b : bundles) ASSERT_FALSE(d.receive("10.0.0.5:4000", b, 0.0));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("TUIO input: %zu-byte bundle of 60 cursors decoded in %.1f us\n", bundles[0].size(),
              s / static_cast<double>(bundles.size()) * 1e6);
  EXPECT_EQ(d.cursor_count(), 60u);
  EXPECT_EQ(d.counters().bundles, bundles.size());
}

}  // namespace
