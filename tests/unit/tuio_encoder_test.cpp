// The TUIO 1.1 encoder and the OSC writer, decoded by liblo (docs/tuio.md): message layouts,
// the mapping, filters and class ids, source splitting within the datagram limit (5,000
// agents), alive/set/fseq consistency over frames of a moving, changing crowd, the 1 Hz alive
// resend, and the show-control events. Then people as /tuio/2Dblb, and TUIO 2.0 (frm, ptr/tok
// + bnd, alv): types, values, exact sizes, frm/alv consistency and splitting of 5,000 agents.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lo/lo.h>

#include "support/osc_receiver.hpp"
#include "throng/tuio/encoder.hpp"
#include "throng/tuio/osc.hpp"
#include "throng/tuio/sender.hpp"

namespace {

using throng::protocol::AgentState;
using throng::protocol::Quantization;
using throng::protocol::View;
using throng::protocol::WireKind;
using throng::test::OscDatagram;
using throng::test::OscDecoder;
using throng::test::OscMessage;
namespace tuio = throng::tuio;

Quantization scene_q() {
  Quantization q;
  q.min_x = -10.0f;
  q.min_y = 0.0f;
  q.max_x = 30.0f;  // 40 m × 20 m
  q.max_y = 20.0f;
  q.tick_rate = 60;
  return q;
}

struct Spec {
  uint32_t id;
  float x, y, vx = 0, vy = 0;
  WireKind kind = WireKind::Virtual;
  uint8_t team = 0, flags = 0;
};

View make_view(const std::vector<Spec>& specs, uint32_t tick = 0) {
  const Quantization q = scene_q();
  View v;
  v.tick = tick;
  for (const Spec& s : specs) {
    v.agents.push_back(q.quantize(s.id, s.x, s.y, s.vx, s.vy,
                                  std::numeric_limits<float>::quiet_NaN(), s.kind, s.team,
                                  s.flags));
  }
  std::sort(v.agents.begin(), v.agents.end(),
            [](const AgentState& a, const AgentState& b) { return a.id < b.id; });
  return v;
}

tuio::EncoderConfig config(size_t max_agents = 0, size_t limit = 4000) {
  tuio::EncoderConfig c;
  c.host = "127.0.0.1";
  c.max_datagram_bytes = limit;
  c.objects.max_agents = max_agents;
  return c;
}

std::vector<OscDatagram> decode_all(const std::vector<std::vector<uint8_t>>& datagrams) {
  OscDecoder decoder;
  std::vector<OscDatagram> out;
  for (const auto& d : datagrams) out.push_back(decoder.decode(d));
  return out;
}

// One decoded TUIO bundle, checked for the layout every bundle must have.
struct Bundle {
  std::string profile;  // "/tuio/2Dcur" …
  std::string source;
  std::vector<int32_t> alive;
  std::vector<OscMessage> sets;
  int32_t fseq = 0;
};

Bundle parse_bundle(const OscDatagram& d) {
  Bundle b;
  EXPECT_TRUE(d.decoded);
  EXPECT_TRUE(d.bundle);
  EXPECT_GE(d.messages.size(), 3u);
  if (d.messages.size() < 3) return b;
  b.profile = d.messages.front().path;
  for (size_t k = 0; k < d.messages.size(); ++k) {
    const OscMessage& m = d.messages[k];
    EXPECT_EQ(m.path, b.profile) << "one profile per bundle";
    EXPECT_FALSE(m.types.empty());
    if (m.types.empty() || m.types[0] != 's') {
      ADD_FAILURE() << "no TUIO command in " << m.path;
      return b;
    }  // the TUIO command
    // Strict receivers take int32 and float32 only (the command and source name aside).
    for (size_t t = 1; t < m.types.size(); ++t) {
      if (m.s(0) == "source") {
        EXPECT_EQ(m.types, "ss");
      } else {
        EXPECT_TRUE(m.types[t] == 'i' || m.types[t] == 'f') << m.path << " " << m.types;
      }
    }
    const std::string& cmd = m.s(0);
    if (k == 0) {
      EXPECT_EQ(cmd, "source");
      b.source = m.s(1);
    } else if (k == 1) {
      EXPECT_EQ(cmd, "alive");
      for (size_t a = 1; a < m.args.size(); ++a) b.alive.push_back(m.i(a));
    } else if (k + 1 == d.messages.size()) {
      EXPECT_EQ(cmd, "fseq");
      EXPECT_EQ(m.types, "si");
      b.fseq = m.i(1);
    } else {
      EXPECT_EQ(cmd, "set");
      EXPECT_EQ(m.types, b.profile == "/tuio/2Dcur" ? "sifffff" : "siiffffffff");
      b.sets.push_back(m);
    }
  }
  return b;
}

const OscMessage* set_of(const Bundle& b, int32_t id) {
  for (const OscMessage& m : b.sets) {
    if (m.i(1) == id) return &m;
  }
  return nullptr;
}

// ---- OSC ----------------------------------------------------------------------------------

TEST(TuioOsc, WriterMatchesLibloSerialiserByteForByte) {
  lo_bundle lb = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message m1 = lo_message_new();
  lo_message_add_string(m1, "source");
  lo_message_add_string(m1, "throng-crowd-0@127.0.0.1");
  lo_bundle_add_message(lb, "/tuio/2Dcur", m1);
  lo_message m2 = lo_message_new();
  lo_message_add_string(m2, "set");
  lo_message_add_int32(m2, 42);
  lo_message_add_float(m2, 0.25f);
  lo_message_add_float(m2, -1.5f);
  lo_bundle_add_message(lb, "/tuio/2Dcur", m2);
  size_t size = 0;
  void* raw = lo_bundle_serialise(lb, nullptr, &size);
  ASSERT_NE(raw, nullptr);
  const std::vector<uint8_t> expected(static_cast<uint8_t*>(raw),
                                      static_cast<uint8_t*>(raw) + size);
  free(raw);
  lo_bundle_free_recursive(lb);

  std::vector<uint8_t> mine;
  tuio::Writer w(mine);
  w.begin_bundle();
  w.begin("/tuio/2Dcur", "ss");
  w.add_string("source");
  w.add_string("throng-crowd-0@127.0.0.1");
  w.begin("/tuio/2Dcur", "siff");
  w.add_string("set");
  w.add_int(42);
  w.add_float(0.25f);
  w.add_float(-1.5f);
  w.finish();
  EXPECT_EQ(mine, expected);

  // A plain message, too.
  lo_message m3 = lo_message_new();
  lo_message_add_string(m3, "plaza");
  size_t msize = 0;
  void* mraw = lo_message_serialise(m3, "/throng/mode", nullptr, &msize);
  const std::vector<uint8_t> mexpected(static_cast<uint8_t*>(mraw),
                                       static_cast<uint8_t*>(mraw) + msize);
  free(mraw);
  lo_message_free(m3);
  std::vector<uint8_t> mmine;
  tuio::Writer w2(mmine);
  w2.begin("/throng/mode", "s");
  w2.add_string("plaza");
  w2.finish();
  EXPECT_EQ(mmine, mexpected);
}

TEST(TuioOsc, SizesAreExact) {
  for (const auto profile : {tuio::Profile::Cursor, tuio::Profile::Object}) {
    for (const size_t n : {0u, 1u, 3u, 17u, 60u}) {
      std::vector<Spec> specs;
      for (uint32_t i = 0; i < n; ++i) {
        specs.push_back({i + 1, 0.1f * static_cast<float>(i), 1.0f, 0.5f, 0.0f,
                         profile == tuio::Profile::Cursor ? WireKind::Tracked : WireKind::Virtual});
      }
      tuio::Encoder enc(scene_q(), config(1000, 65000));
      std::vector<std::vector<uint8_t>> out;
      enc.encode(make_view(specs), 0.0, out);
      const size_t index = profile == tuio::Profile::Cursor ? 0 : out.size() - 1;
      ASSERT_FALSE(out.empty());
      const size_t name = enc.source_name(index).size();
      if (profile == tuio::Profile::Object && n == 0) continue;  // no object source then
      EXPECT_EQ(out[index].size(), tuio::bundle_bytes(profile, name, n, n)) << n;
    }
  }
}

// ---- Encoder ------------------------------------------------------------------------------

TEST(TuioEncoder, PeopleAreCursorsWithTheMapping) {
  // Two tracked (one a ghost), a remote player, three virtual agents; no 2Dobj by default.
  const View view =
      make_view({{7, -10.0f, 0.0f, 4.0f, 2.0f, WireKind::Tracked},
                 {9, 10.0f, 5.0f, 0, 0, WireKind::Tracked, 0, throng::protocol::kFlagGhost},
                 {12, 30.0f, 20.0f, 0, 0, WireKind::Remote, 2},
                 {1, 0, 0},
                 {2, 1, 1},
                 {3, 2, 2}});
  tuio::Encoder enc(scene_q(), config());
  std::vector<std::vector<uint8_t>> out;
  const tuio::FrameStats st = enc.encode(view, 0.0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(st.cursors, 3u);
  EXPECT_EQ(st.objects, 0u);
  const Bundle b = parse_bundle(decode_all(out)[0]);
  EXPECT_EQ(b.profile, "/tuio/2Dcur");
  EXPECT_EQ(b.source, "throng-crowd-0@127.0.0.1");
  EXPECT_EQ(std::set<int32_t>(b.alive.begin(), b.alive.end()), (std::set<int32_t>{7, 9, 12}));
  EXPECT_EQ(b.fseq, 1);
  ASSERT_EQ(b.sets.size(), 3u);
  // (−10, 0) is the bottom-left corner: TUIO (0, 1) with y flipped; velocity 4 m/s over 40 m.
  const OscMessage* a = set_of(b, 7);
  ASSERT_NE(a, nullptr);
  EXPECT_FLOAT_EQ(a->f(2), 0.0f);
  EXPECT_FLOAT_EQ(a->f(3), 1.0f);
  EXPECT_NEAR(a->f(4), 0.1f, 1e-4);
  EXPECT_NEAR(a->f(5), -0.1f, 1e-4);  // 2 m/s up the scene over 20 m, y flipped
  EXPECT_FLOAT_EQ(a->f(6), 0.0f);     // no acceleration in a first frame
  const OscMessage* g = set_of(b, 9);
  ASSERT_NE(g, nullptr);
  EXPECT_NEAR(g->f(2), 0.5f, 1e-4);
  EXPECT_NEAR(g->f(3), 0.75f, 1e-4);
  const OscMessage* r = set_of(b, 12);
  ASSERT_NE(r, nullptr);
  EXPECT_NEAR(r->f(2), 1.0f, 1e-4);
  EXPECT_NEAR(r->f(3), 0.0f, 1e-4);
}

TEST(TuioEncoder, MappingOffsetScaleAndNoFlip) {
  tuio::EncoderConfig c = config();
  c.mapping.flip_y = false;
  c.mapping.offset_x = 0.1f;
  c.mapping.scale_x = 0.5f;
  c.mapping.clamp = false;
  tuio::Encoder enc(scene_q(), c);
  const auto [x, y] = enc.normalise(10.0f, 5.0f);
  EXPECT_NEAR(x, 0.1f + 0.5f * 0.5f, 1e-6);
  EXPECT_NEAR(y, 0.25f, 1e-6);
  const auto [x2, y2] = enc.normalise(70.0f, -20.0f);  // outside, not clamped
  EXPECT_GT(x2, 1.0f);
  EXPECT_LT(y2, 0.0f);
  tuio::Encoder clamped(scene_q(), config());
  const auto [x3, y3] = clamped.normalise(70.0f, -20.0f);
  EXPECT_EQ(x3, 1.0f);
  EXPECT_EQ(y3, 1.0f);
}

TEST(TuioEncoder, ObjectsAreFilteredCappedAndCarryClassIds) {
  using throng::protocol::kFlagLeader;
  const std::vector<Spec> specs = {
      {1, 0, 5, 1, 0, WireKind::Virtual, 1, kFlagLeader},  // team 1 leader
      {2, 1, 5, 0, 0, WireKind::Virtual, 1},               // team 1 follower
      {3, 2, 5, 0, 0, WireKind::Virtual, 2},               // team 2 follower
      {4, 25, 15, 0, 0, WireKind::Virtual, 0},             // no team, far corner
      {5, 3, 5, 0, 0, WireKind::Virtual, 0},
      {6, 4, 5, 0, 0, WireKind::Tracked, 1},  // a person: a cursor, never an object
  };
  {
    tuio::Encoder enc(scene_q(), config(100));
    std::vector<std::vector<uint8_t>> out;
    enc.encode(make_view(specs), 0.0, out);
    ASSERT_EQ(out.size(), 2u);
    const auto d = decode_all(out);
    const Bundle cur = parse_bundle(d[0]);
    const Bundle obj = parse_bundle(d[1]);
    EXPECT_EQ(cur.alive, (std::vector<int32_t>{6}));
    EXPECT_EQ(obj.profile, "/tuio/2Dobj");
    EXPECT_EQ(obj.source, "throng-crowd-1@127.0.0.1");
    EXPECT_EQ(obj.alive, (std::vector<int32_t>{1, 2, 3, 4, 5}));
    EXPECT_EQ(cur.fseq, obj.fseq);
    EXPECT_EQ(set_of(obj, 1)->i(2), tuio::class_id(1, tuio::ObjectKind::Leader));
    EXPECT_EQ(set_of(obj, 1)->i(2), 17);
    EXPECT_EQ(set_of(obj, 2)->i(2), 16);
    EXPECT_EQ(set_of(obj, 3)->i(2), 32);
    EXPECT_EQ(set_of(obj, 4)->i(2), 0);
    // Angle: moving +x is 0 (y flipped, still 0); turning speed and accelerations zero.
    EXPECT_NEAR(set_of(obj, 1)->f(5), 0.0f, 1e-4);
  }
  const auto objects_with = [&](tuio::ObjectFilter f) {
    tuio::EncoderConfig c = config();
    c.objects = std::move(f);
    tuio::Encoder enc(scene_q(), c);
    std::vector<std::vector<uint8_t>> out;
    enc.encode(make_view(specs), 0.0, out);
    std::set<int32_t> ids;
    for (const auto& d : decode_all(out)) {
      const Bundle b = parse_bundle(d);
      if (b.profile == "/tuio/2Dobj") ids.insert(b.alive.begin(), b.alive.end());
    }
    return ids;
  };
  const auto filter = [](size_t max) {
    tuio::ObjectFilter f;
    f.max_agents = max;
    return f;
  };
  EXPECT_EQ(objects_with(filter(2)), (std::set<int32_t>{1, 2}));
  EXPECT_EQ(objects_with(filter(0)), (std::set<int32_t>{}));
  tuio::ObjectFilter f = filter(9);
  f.followers = false;
  EXPECT_EQ(objects_with(f), (std::set<int32_t>{1}));
  f = filter(9);
  f.leaders = false;
  EXPECT_EQ(objects_with(f), (std::set<int32_t>{2, 3, 4, 5}));
  f = filter(9);
  f.teams = {1, 0};
  EXPECT_EQ(objects_with(f), (std::set<int32_t>{1, 2, 4, 5}));
  f = filter(9);
  f.region = tuio::Region{20, 10, 30, 20};
  EXPECT_EQ(objects_with(f), (std::set<int32_t>{4}));
}

TEST(TuioEncoder, ObjectsAlreadySentKeepTheirPlaceUnderTheCap) {
  tuio::Encoder enc(scene_q(), config(2));
  std::vector<std::vector<uint8_t>> out;
  enc.encode(make_view({{5, 0, 0}, {6, 1, 1}}), 0.0, out);
  out.clear();
  // A lower id arrives: 5 and 6 stay, 3 waits for a place.
  enc.encode(make_view({{3, 2, 2}, {5, 0, 0}, {6, 1, 1}}), 0.1, out);
  std::set<int32_t> ids;
  for (const auto& d : decode_all(out)) {
    const Bundle b = parse_bundle(d);
    if (b.profile == "/tuio/2Dobj") ids.insert(b.alive.begin(), b.alive.end());
  }
  EXPECT_EQ(ids, (std::set<int32_t>{}));  // nothing changed: no object bundle at all
  out.clear();
  enc.encode(make_view({{3, 2, 2}, {6, 1, 1}}), 0.2, out);  // 5 leaves: 3 takes its place
  for (const auto& d : decode_all(out)) {
    const Bundle b = parse_bundle(d);
    if (b.profile == "/tuio/2Dobj") ids.insert(b.alive.begin(), b.alive.end());
  }
  EXPECT_EQ(ids, (std::set<int32_t>{3, 6}));
}

// Checks one frame's datagrams against the crowd and the receiver's running view of every
// source; returns the frame's fseq (0 when it sent nothing).
struct Receiver {
  std::map<std::string, std::set<int32_t>> alive;  // by source
  std::map<int32_t, std::string> source_of;
  int32_t last_fseq = 0;
  size_t largest = 0;

  int32_t take(const std::vector<std::vector<uint8_t>>& out, size_t limit) {
    int32_t fseq = 0;
    for (const auto& d : decode_all(out)) {
      EXPECT_LE(d.bytes, limit);
      largest = std::max(largest, d.bytes);
      const Bundle b = parse_bundle(d);
      if (fseq == 0) fseq = b.fseq;
      EXPECT_EQ(b.fseq, fseq) << "one fseq per frame";
      const std::set<int32_t> ids(b.alive.begin(), b.alive.end());
      EXPECT_EQ(ids.size(), b.alive.size()) << "duplicate in alive";
      for (const OscMessage& s : b.sets) EXPECT_TRUE(ids.contains(s.i(1))) << "set not alive";
      for (const int32_t id : ids) {
        const auto [it, fresh] = source_of.try_emplace(id, b.source);
        if (!fresh && !alive[it->second].contains(id)) it->second = b.source;  // it came back
        EXPECT_EQ(it->second, b.source) << "id " << id << " moved between live sources";
      }
      for (const int32_t gone : alive[b.source]) {
        if (!ids.contains(gone)) source_of.erase(gone);
      }
      alive[b.source] = ids;
    }
    if (fseq != 0) {
      EXPECT_GT(fseq, last_fseq);
      last_fseq = fseq;
    }
    return fseq;
  }
  [[nodiscard]] std::set<int32_t> all() const {
    std::set<int32_t> out;
    for (const auto& [name, ids] : alive) {
      for (const int32_t id : ids) {
        EXPECT_TRUE(out.insert(id).second) << "id " << id << " in two sources";
      }
    }
    return out;
  }
};

void run_crowd(size_t limit, size_t* sources_out, size_t* largest_out, double* encode_us_out) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(-10.0f, 30.0f), uy(0.0f, 20.0f), uv(-1.5f, 1.5f);
  std::vector<Spec> crowd;
  uint32_t next_id = 1;
  for (int i = 0; i < 5000; ++i) crowd.push_back({next_id++, ux(rng), uy(rng), uv(rng), uv(rng)});
  for (int i = 0; i < 40; ++i) {
    crowd.push_back({next_id++, ux(rng), uy(rng), uv(rng), uv(rng), WireKind::Tracked});
  }
  tuio::Encoder enc(scene_q(), config(5000, limit));
  Receiver rx;
  double encode_s = 0;
  int frames = 0;
  for (int frame = 0; frame < 12; ++frame) {
    // Everyone walks; some leave, some arrive.
    for (Spec& s : crowd) {
      s.x = std::clamp(s.x + s.vx / 30.0f, -10.0f, 30.0f);
      s.y = std::clamp(s.y + s.vy / 30.0f, 0.0f, 20.0f);
    }
    if (frame > 0) {
      for (int k = 0; k < 25; ++k)
        crowd.erase(crowd.begin() + static_cast<long>(rng() % crowd.size()));
      for (int k = 0; k < 25; ++k) {
        crowd.push_back({next_id++, ux(rng), uy(rng), uv(rng), uv(rng),
                         k % 5 == 0 ? WireKind::Tracked : WireKind::Virtual});
      }
    }
    const View view = make_view(crowd, static_cast<uint32_t>(frame));
    std::vector<std::vector<uint8_t>> out;
    const auto start = std::chrono::steady_clock::now();
    enc.encode(view, frame / 30.0, out);
    encode_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++frames;
    ASSERT_GT(rx.take(out, limit), 0);
    // Every live agent is alive in exactly one source (5,000 virtual fit under the cap until
    // arrivals pass it: then the oldest keep their places).
    const std::set<int32_t> seen = rx.all();
    size_t virtual_alive = 0, people_alive = 0;
    for (const Spec& s : crowd) {
      if (s.kind == WireKind::Tracked) {
        EXPECT_TRUE(seen.contains(static_cast<int32_t>(s.id))) << s.id;
        ++people_alive;
      } else if (seen.contains(static_cast<int32_t>(s.id))) {
        ++virtual_alive;
      }
    }
    EXPECT_EQ(seen.size(), virtual_alive + people_alive);
    EXPECT_EQ(virtual_alive, std::min<size_t>(5000, crowd.size() - people_alive));
  }
  *sources_out = enc.source_count();
  *largest_out = rx.largest;
  *encode_us_out = encode_s / frames * 1e6;
}

TEST(TuioEncoder, FiveThousandAgentsSplitIntoSourcesWithinTheLimit) {
  for (const size_t limit : {tuio::kLoopbackDatagramBytes, tuio::kNetworkDatagramBytes}) {
    size_t sources = 0, largest = 0;
    double encode_us = 0;
    run_crowd(limit, &sources, &largest, &encode_us);
    const size_t per_obj = tuio::source_capacity(tuio::Profile::Object, 26, limit);
    std::printf(
        "limit %zu bytes: %zu sources (%zu objects per source), largest datagram %zu "
        "bytes, encode %.0f us per frame\n",
        limit, sources, per_obj, largest, encode_us);
    EXPECT_GE(sources, 5000 / per_obj);
    EXPECT_GT(largest, limit * 3 / 4) << "sources should be well filled";
  }
}

TEST(TuioEncoder, AliveIsResentOnceASecondWhenNothingMoves) {
  const View still = make_view({{1, 0, 0, 0, 0, WireKind::Tracked}, {2, 5, 5}});
  tuio::Encoder enc(scene_q(), config(10));
  std::vector<std::vector<uint8_t>> out;
  enc.encode(still, 0.0, out);
  ASSERT_EQ(out.size(), 2u);  // both sources announce themselves
  int32_t last = parse_bundle(decode_all(out)[0]).fseq;
  std::map<int32_t, std::vector<float>> first;  // id → x y of its first set
  for (const auto& d : decode_all(out)) {
    const Bundle b = parse_bundle(d);
    const size_t x = b.profile == "/tuio/2Dcur" ? 2 : 3;  // 2Dobj: a class id before x
    for (const OscMessage& m : b.sets) first[m.i(1)] = {m.f(x), m.f(x + 1)};
  }
  ASSERT_EQ(first.size(), 2u);
  std::vector<double> resent_at;
  for (int tick = 1; tick <= 200; ++tick) {  // 60 Hz frames, 3.3 s
    out.clear();
    enc.encode(still, tick / 60.0, out);
    if (out.empty()) continue;
    resent_at.push_back(tick / 60.0);
    ASSERT_EQ(out.size(), 2u);
    for (const auto& d : decode_all(out)) {
      const Bundle b = parse_bundle(d);
      // Nothing moved, yet every live id has its set again: a reference client that started
      // late (or lost the first datagram) creates it only from a set.
      ASSERT_EQ(b.alive.size(), 1u);
      ASSERT_EQ(b.sets.size(), 1u);
      EXPECT_EQ(b.sets[0].i(1), b.alive[0]);
      ASSERT_TRUE(first.contains(b.alive[0]));
      const size_t x = b.profile == "/tuio/2Dcur" ? 2 : 3;
      EXPECT_EQ(b.sets[0].f(x), first[b.alive[0]][0]);
      EXPECT_EQ(b.sets[0].f(x + 1), first[b.alive[0]][1]);
      EXPECT_GT(b.fseq, last);
    }
    last = parse_bundle(decode_all(out)[0]).fseq;
  }
  ASSERT_EQ(resent_at.size(), 3u);
  EXPECT_NEAR(resent_at[0], 1.0, 0.02);
  EXPECT_NEAR(resent_at[1], 2.0, 0.02);
  EXPECT_NEAR(resent_at[2], 3.0, 0.02);
  // A move: only its source sends, with a set for it and the acceleration it had.
  out.clear();
  enc.encode(make_view({{1, 0.5f, 0, 3, 0, WireKind::Tracked}, {2, 5, 5}}), 3.4, out);
  ASSERT_EQ(out.size(), 1u);
  const Bundle b = parse_bundle(decode_all(out)[0]);
  EXPECT_EQ(b.profile, "/tuio/2Dcur");
  ASSERT_EQ(b.sets.size(), 1u);
  EXPECT_GT(b.sets[0].f(6), 0.0f);  // it sped up
}

TEST(TuioEncoder, ASourceWhoseDatagramWasNotSentSendsEverySetNextFrame) {
  const View still = make_view(
      {{1, 0, 0, 0, 0, WireKind::Tracked}, {2, 3, 4, 0, 0, WireKind::Tracked}, {3, 5, 5}});
  const View moved = make_view(
      {{1, 0, 0, 0, 0, WireKind::Tracked}, {2, 3, 4, 0, 0, WireKind::Tracked}, {3, 6, 5}});
  tuio::Encoder enc(scene_q(), config(10));
  std::vector<std::vector<uint8_t>> out;
  enc.encode(still, 0.0, out);
  ASSERT_EQ(out.size(), 2u);
  const Bundle people = parse_bundle(decode_all(out)[0]);
  ASSERT_EQ(people.profile, "/tuio/2Dcur");
  ASSERT_EQ(people.sets.size(), 2u);
  enc.resend(0);  // the people's datagram did not go out
  out.clear();
  enc.encode(still, 0.1, out);  // nothing moved, the alive resend is far off
  ASSERT_EQ(out.size(), 1u) << "only the source that was not sent";
  const Bundle again = parse_bundle(decode_all(out)[0]);
  EXPECT_EQ(again.profile, "/tuio/2Dcur");
  EXPECT_EQ(again.alive, people.alive);
  ASSERT_EQ(again.sets.size(), 2u);
  for (const OscMessage& m : people.sets) {
    const OscMessage* r = set_of(again, m.i(1));
    ASSERT_NE(r, nullptr);
    EXPECT_EQ(r->f(2), m.f(2));
    EXPECT_EQ(r->f(3), m.f(3));
  }
  out.clear();
  enc.encode(still, 0.2, out);
  EXPECT_TRUE(out.empty()) << "once sent, quiet again";
  // A datagram's index counts this encode's datagrams: here the objects' is the only one.
  enc.encode(moved, 0.3, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(parse_bundle(decode_all(out)[0]).profile, "/tuio/2Dobj");
  enc.resend(0);
  enc.resend(5);  // no such datagram: ignored
  out.clear();
  enc.encode(moved, 0.4, out);
  ASSERT_EQ(out.size(), 1u);
  const Bundle objects = parse_bundle(decode_all(out)[0]);
  EXPECT_EQ(objects.profile, "/tuio/2Dobj");
  EXPECT_EQ(objects.sets.size(), 1u);
}

TEST(TuioEncoder, FseqWrapsToOneAfterInt32Max) {
  constexpr int32_t max = std::numeric_limits<int32_t>::max();
  static_assert(tuio::next_fseq(max) == 1);  // never signed overflow (constexpr would refuse it)
  EXPECT_EQ(tuio::next_fseq(0), 1);
  EXPECT_EQ(tuio::next_fseq(41), 42);
  EXPECT_EQ(tuio::next_fseq(max - 1), max);
  EXPECT_EQ(tuio::next_fseq(max), 1);
  // The encoder's frames use it: 1, 2, … from the first.
  tuio::Encoder enc(scene_q(), config());
  std::vector<std::vector<uint8_t>> out;
  enc.encode(make_view({{1, 0, 0, 0, 0, WireKind::Tracked}}), 0.0, out);
  EXPECT_EQ(enc.fseq(), 1);
  enc.encode(make_view({{1, 1, 0, 0, 0, WireKind::Tracked}}), 0.1, out);
  EXPECT_EQ(enc.fseq(), tuio::next_fseq(1));
}

TEST(TuioEncoder, LeaversDropOutOfAliveAndSourcesStay) {
  tuio::Encoder enc(scene_q(), config());
  std::vector<std::vector<uint8_t>> out;
  enc.encode(make_view({{1, 0, 0, 0, 0, WireKind::Tracked}, {2, 1, 1, 0, 0, WireKind::Tracked}}),
             0.0, out);
  out.clear();
  enc.encode(make_view({{2, 1, 1, 0, 0, WireKind::Tracked}}), 0.1, out);
  ASSERT_EQ(out.size(), 1u);
  Bundle b = parse_bundle(decode_all(out)[0]);
  EXPECT_EQ(b.alive, (std::vector<int32_t>{2}));
  EXPECT_TRUE(b.sets.empty());
  out.clear();
  enc.encode(make_view({}), 0.2, out);
  ASSERT_EQ(out.size(), 1u);
  b = parse_bundle(decode_all(out)[0]);
  EXPECT_TRUE(b.alive.empty());
  EXPECT_EQ(b.fseq, 3);
}

TEST(TuioEncoder, APersonWhoBecomesAVirtualAgentMovesFromCursorToObject) {
  tuio::Encoder enc(scene_q(), config(10));
  std::vector<std::vector<uint8_t>> out;
  enc.encode(make_view({{5, 1, 1, 0, 0, WireKind::Tracked}, {6, 2, 2}}), 0.0, out);
  out.clear();
  enc.encode(make_view({{5, 1, 1}, {6, 2, 2}}), 0.1, out);  // 5 handed to the simulation
  std::map<std::string, Bundle> by_profile;
  for (const auto& d : decode_all(out)) {
    const Bundle b = parse_bundle(d);
    by_profile[b.profile] = b;
  }
  ASSERT_EQ(by_profile.size(), 2u);
  EXPECT_TRUE(by_profile["/tuio/2Dcur"].alive.empty());
  EXPECT_EQ(by_profile["/tuio/2Dobj"].alive, (std::vector<int32_t>{6, 5}));
  ASSERT_EQ(by_profile["/tuio/2Dobj"].sets.size(), 1u);
  EXPECT_EQ(by_profile["/tuio/2Dobj"].sets[0].i(1), 5);
}

TEST(TuioEncoder, RejectsBadConfigs) {
  tuio::EncoderConfig c = config();
  EXPECT_TRUE(tuio::validate(c).ok());
  c.max_datagram_bytes = 100;
  EXPECT_FALSE(tuio::validate(c).ok());
  c = config();
  c.mapping.scale_x = 0;
  EXPECT_FALSE(tuio::validate(c).ok());
  c = config();
  c.alive_interval_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(tuio::validate(c).ok());
  c = config();
  c.objects.region = tuio::Region{5, 5, 1, 10};
  EXPECT_FALSE(tuio::validate(c).ok());
}

// ---- Show-control events ------------------------------------------------------------------

TEST(TuioEvents, ShowControlMessages) {
  tuio::Encoder enc(scene_q(), config());
  OscDecoder decoder;
  OscDatagram d = decoder.decode(tuio::encode_event(tuio::ShowEvent::enter(31, 10.0f, 5.0f), enc));
  ASSERT_TRUE(d.decoded);
  ASSERT_EQ(d.messages.size(), 1u);
  EXPECT_FALSE(d.bundle);
  EXPECT_EQ(d.messages[0].path, "/throng/track/enter");
  EXPECT_EQ(d.messages[0].types, "iff");
  EXPECT_EQ(d.messages[0].i(0), 31);
  EXPECT_NEAR(d.messages[0].f(1), 0.5f, 1e-5);
  EXPECT_NEAR(d.messages[0].f(2), 0.75f, 1e-5);

  d = decoder.decode(tuio::encode_event(tuio::ShowEvent::leave(31), enc));
  EXPECT_EQ(d.messages.at(0).path, "/throng/track/leave");
  EXPECT_EQ(d.messages.at(0).types, "i");
  EXPECT_EQ(d.messages.at(0).i(0), 31);

  d = decoder.decode(tuio::encode_event(tuio::ShowEvent::score(2, 7), enc));
  EXPECT_EQ(d.messages.at(0).path, "/throng/score");
  EXPECT_EQ(d.messages.at(0).types, "ii");
  EXPECT_EQ(d.messages.at(0).i(0), 2);
  EXPECT_EQ(d.messages.at(0).i(1), 7);

  d = decoder.decode(tuio::encode_event(tuio::ShowEvent::mode("herding"), enc));
  EXPECT_EQ(d.messages.at(0).path, "/throng/mode");
  EXPECT_EQ(d.messages.at(0).types, "s");
  EXPECT_EQ(d.messages.at(0).s(0), "herding");
}

// ---- Destinations -------------------------------------------------------------------------

TEST(TuioDestinations, ParsesHostPortLists) {
  auto one = tuio::parse_endpoints("127.0.0.1:3333");
  ASSERT_TRUE(one.ok()) << one.error().message;
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ((*one)[0].host, "127.0.0.1");
  EXPECT_EQ((*one)[0].port, 3333);
  auto many = tuio::parse_endpoints("localhost:3333,10.0.0.5:3334,[::1]:9000");
  ASSERT_TRUE(many.ok()) << many.error().message;
  ASSERT_EQ(many->size(), 3u);
  EXPECT_EQ((*many)[2].host, "::1");
  EXPECT_EQ((*many)[2].text(), "[::1]:9000");
  for (const char* bad : {"", "127.0.0.1", "127.0.0.1:", ":3333", "h:0", "h:65536", "h:33a", "a:1,",
                          "::1:3333", "[::1]3333", "h:-1"}) {
    EXPECT_FALSE(tuio::parse_endpoints(bad).ok()) << bad;
  }
}

// ---- People as 2Dblb, and TUIO 2.0 ---------------------------------------------------------

TEST(TuioBlobs, PeopleAreBlobsWithTheirSize) {
  tuio::EncoderConfig c = config();
  c.people_as_blobs = true;
  c.person_radius_m = 0.4f;
  tuio::Encoder enc(scene_q(), c);
  std::vector<std::vector<uint8_t>> out;
  // Walking east at 1 m/s from (10, 5); a virtual agent (not a person) stays out of it.
  enc.encode(make_view({{7, 10.0f, 5.0f, 1.0f, 0.0f, WireKind::Tracked}, {8, 0, 0}}), 0.0, out);
  ASSERT_EQ(out.size(), 1u);
  const OscDatagram d = decode_all(out)[0];
  ASSERT_TRUE(d.decoded);
  ASSERT_EQ(d.messages.size(), 4u);  // source, alive, set, fseq
  for (const OscMessage& m : d.messages) EXPECT_EQ(m.path, "/tuio/2Dblb");
  EXPECT_EQ(d.messages[1].types, "si");
  const OscMessage& set = d.messages[2];
  ASSERT_EQ(set.types, "sifffffffffff");  // s_id x y a w h f X Y A m r
  EXPECT_EQ(set.i(1), 7);
  EXPECT_NEAR(set.f(2), 0.5f, 1e-4);
  EXPECT_NEAR(set.f(3), 0.75f, 1e-4);
  EXPECT_NEAR(set.f(4), 0.0f, 1e-3);               // heading east: angle 0 (clockwise in TUIO)
  const float w = 0.8f / 40.0f, h = 0.8f / 20.0f;  // the body's diameter over the floor's
  EXPECT_FLOAT_EQ(set.f(5), w);
  EXPECT_FLOAT_EQ(set.f(6), h);
  EXPECT_NEAR(set.f(7), 3.14159265f / 4.0f * w * h, 1e-7);
  EXPECT_NEAR(set.f(8), 1.0f / 40.0f, 1e-4);
  EXPECT_EQ(out[0].size(),
            tuio::bundle_bytes(tuio::Profile::Blob, enc.source_name(0).size(), 1, 1));
  for (const size_t limit : {tuio::kLoopbackDatagramBytes, tuio::kNetworkDatagramBytes}) {
    const size_t n = tuio::source_capacity(tuio::Profile::Blob, 24, limit);
    std::printf("limit %zu bytes: %zu blobs per source (%zu bytes)\n", limit, n,
                tuio::bundle_bytes(tuio::Profile::Blob, 24, n, n));
    EXPECT_LE(tuio::bundle_bytes(tuio::Profile::Blob, 24, n, n), limit);
    EXPECT_GT(tuio::bundle_bytes(tuio::Profile::Blob, 24, n + 1, n + 1), limit);
  }

  // Turning on the spot is news for a blob (its angle), not for a cursor.
  out.clear();
  enc.encode(make_view({{7, 10.0f, 5.0f, 0.0f, 1.0f, WireKind::Tracked}}), 0.1, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(decode_all(out)[0].messages.size(), 4u);
}

// One TUIO 2.0 bundle, checked for its layout: frm, then (ptr|tok, bnd) pairs, then alv.
struct Frame2 {
  int32_t frame = 0;
  uint64_t time = 0;
  int32_t dim = 0;
  std::string source;
  std::vector<OscMessage> components, bounds;
  std::vector<int32_t> alive;
};

Frame2 parse_frame2(const OscDatagram& d) {
  Frame2 f;
  EXPECT_TRUE(d.decoded);
  EXPECT_TRUE(d.bundle);
  if (d.messages.size() < 2) {
    ADD_FAILURE() << "a TUIO 2.0 bundle has frm and alv at least";
    return f;
  }
  const OscMessage& frm = d.messages.front();
  EXPECT_EQ(frm.path, "/tuio2/frm");
  EXPECT_EQ(frm.types, "itis");
  if (frm.types != "itis") return f;
  f.frame = frm.i(0);
  f.time = frm.t(1);
  f.dim = frm.i(2);
  f.source = frm.s(3);
  const OscMessage& alv = d.messages.back();
  EXPECT_EQ(alv.path, "/tuio2/alv");
  EXPECT_EQ(alv.types.find_first_not_of('i'), std::string::npos);
  for (size_t k = 0; k < alv.args.size(); ++k) f.alive.push_back(alv.i(k));
  for (size_t k = 1; k + 1 < d.messages.size(); k += 2) {
    const OscMessage& c = d.messages[k];
    EXPECT_TRUE(c.path == "/tuio2/ptr" || c.path == "/tuio2/tok") << c.path;
    EXPECT_EQ(c.types, c.path == "/tuio2/ptr" ? "iiifffffffffff" : "iiiffffffff");
    if (k + 1 >= d.messages.size() - 1) {
      ADD_FAILURE() << c.path << " without its bnd";
      break;
    }
    const OscMessage& b = d.messages[k + 1];
    EXPECT_EQ(b.path, "/tuio2/bnd");
    EXPECT_EQ(b.types, "ifffffffffff");
    EXPECT_EQ(b.i(0), c.i(0)) << "bnd follows its component";
    f.components.push_back(c);
    f.bounds.push_back(b);
  }
  return f;
}

tuio::EncoderConfig config2(size_t max_agents = 0, size_t limit = 4000) {
  tuio::EncoderConfig c = config(max_agents, limit);
  c.version = 2;
  c.unix_origin_s = 1.7e9;
  return c;
}

TEST(Tuio2, PeopleArePointersAgentsTokensEachWithBounds) {
  tuio::Encoder enc(scene_q(), config2(10));
  std::vector<std::vector<uint8_t>> out;
  const View view =
      make_view({{7, -10.0f, 0.0f, 4.0f, 2.0f, WireKind::Tracked},
                 {20, 10.0f, 10.0f, 0, 0, WireKind::Virtual, 2, throng::protocol::kFlagLeader},
                 {21, 20.0f, 10.0f, 0, 0, WireKind::Virtual, 3}});
  enc.encode(view, 2.5, out);
  ASSERT_EQ(out.size(), 2u);  // the people's source and one of tokens
  const auto decoded = decode_all(out);
  const Frame2 people = parse_frame2(decoded[0]);
  const Frame2 agents = parse_frame2(decoded[1]);
  EXPECT_EQ(people.source, "throng-crowd:0@127.0.0.1");  // TUIO 2.0: name:instance@address
  EXPECT_EQ(agents.source, "throng-crowd:1@127.0.0.1");
  EXPECT_EQ(people.frame, 1);
  EXPECT_EQ(agents.frame, 1);  // one frame id for all the frame's bundles
  EXPECT_EQ(people.time, tuio::ntp_time_tag(1.7e9 + 2.5));
  EXPECT_EQ(people.time >> 32, static_cast<uint64_t>(1.7e9 + 2.5 + 2208988800.0));  // NTP
  EXPECT_EQ(people.time & 0xffffffffu, 1u << 31);                                   // 0.5 s
  EXPECT_EQ(people.dim, (4000 << 16) | 2000);  // 40 × 20 m in centimetres
  EXPECT_EQ(people.alive, (std::vector<int32_t>{7}));
  EXPECT_EQ(std::set<int32_t>(agents.alive.begin(), agents.alive.end()),
            (std::set<int32_t>{20, 21}));

  ASSERT_EQ(people.components.size(), 1u);
  const OscMessage& ptr = people.components[0];
  EXPECT_EQ(ptr.path, "/tuio2/ptr");
  EXPECT_EQ(ptr.i(0), 7);
  EXPECT_FLOAT_EQ(ptr.f(3), 0.0f);  // x, y: the bottom-left corner, y flipped
  EXPECT_FLOAT_EQ(ptr.f(4), 1.0f);
  EXPECT_NEAR(ptr.f(9), 0.1f, 1e-4);    // x velocity: 4 m/s over 40 m
  EXPECT_NEAR(ptr.f(10), -0.1f, 1e-4);  // y velocity, flipped
  const OscMessage& bnd = people.bounds[0];
  EXPECT_FLOAT_EQ(bnd.f(4), 0.6f / 40.0f);  // width: the default 0.3 m radius
  EXPECT_FLOAT_EQ(bnd.f(5), 0.6f / 20.0f);

  for (const OscMessage& tok : agents.components) {
    EXPECT_EQ(tok.path, "/tuio2/tok");
    if (tok.i(0) == 20) {  // a leader (kind 1) of team 2
      EXPECT_EQ(tok.i(1), (1 << 16) | 2);
      EXPECT_EQ(tok.i(2), tuio::class_id(2, tuio::ObjectKind::Leader));
      EXPECT_NEAR(tok.f(3), 0.5f, 1e-4);
      EXPECT_NEAR(tok.f(4), 0.5f, 1e-4);
    } else {
      EXPECT_EQ(tok.i(0), 21);
      EXPECT_EQ(tok.i(1), 3);  // a follower (kind 0) of team 3
    }
  }
  for (size_t k = 0; k < out.size(); ++k) {
    const bool tokens = k == 1;
    const size_t n = tokens ? 2 : 1;
    EXPECT_EQ(out[k].size(),
              tuio::bundle_bytes(tokens ? tuio::Profile::Object : tuio::Profile::Cursor,
                                 enc.source_name(k).size(), n, n, 2));
  }

  // Nothing moves: nothing to send, until the resend a second later, which has every live id's
  // ptr (tok) and bnd again (a TUIO 2.0 client too creates a pointer only from its message).
  const Frame2 sent = parse_frame2(decode_all(out)[0]);
  ASSERT_EQ(sent.components.size(), 1u);
  out.clear();
  enc.encode(view, 2.6, out);
  EXPECT_TRUE(out.empty());
  enc.encode(view, 3.6, out);
  ASSERT_EQ(out.size(), 2u);
  const Frame2 resend = parse_frame2(decode_all(out)[0]);
  EXPECT_EQ(resend.frame, 2);
  EXPECT_EQ(resend.alive, (std::vector<int32_t>{7}));
  ASSERT_EQ(resend.components.size(), 1u);
  ASSERT_EQ(resend.bounds.size(), 1u);
  EXPECT_EQ(resend.components[0].path, "/tuio2/ptr");
  EXPECT_EQ(resend.components[0].i(0), 7);
  EXPECT_EQ(resend.components[0].f(3), sent.components[0].f(3));
  EXPECT_EQ(resend.components[0].f(4), sent.components[0].f(4));
  EXPECT_EQ(resend.bounds[0].i(0), 7);
  EXPECT_EQ(out[0].size(), tuio::bundle_bytes(tuio::Profile::Cursor, 24, 1, 1, 2));
  const Frame2 tokens = parse_frame2(decode_all(out)[1]);
  EXPECT_EQ(tokens.components.size(), tokens.alive.size());
}

TEST(Tuio2, FiveThousandAgentsSplitWithinTheLimit) {
  for (const size_t limit : {tuio::kLoopbackDatagramBytes, tuio::kNetworkDatagramBytes}) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> ux(-10.0f, 30.0f), uy(0.0f, 20.0f), uv(-1.5f, 1.5f);
    std::vector<Spec> crowd;
    for (uint32_t i = 1; i <= 5040; ++i) {
      crowd.push_back({i, ux(rng), uy(rng), uv(rng), uv(rng),
                       i > 5000 ? WireKind::Tracked : WireKind::Virtual});
    }
    tuio::Encoder enc(scene_q(), config2(5000, limit));
    OscDecoder decoder;
    size_t largest = 0;
    for (int frame = 1; frame <= 3; ++frame) {
      for (Spec& s : crowd) s.x = std::clamp(s.x + s.vx / 30.0f, -10.0f, 30.0f);
      std::vector<std::vector<uint8_t>> out;
      enc.encode(make_view(crowd), frame / 30.0, out);
      std::map<int32_t, std::string> where;  // id → its source
      std::set<std::string> sources;
      for (const auto& bytes : out) {
        EXPECT_LE(bytes.size(), limit);
        largest = std::max(largest, bytes.size());
        const Frame2 f = parse_frame2(decoder.decode(bytes));
        EXPECT_EQ(f.frame, frame);
        EXPECT_TRUE(sources.insert(f.source).second) << "one bundle per source";
        const std::set<int32_t> alive(f.alive.begin(), f.alive.end());
        for (const int32_t id : f.alive) {
          EXPECT_TRUE(where.emplace(id, f.source).second) << id << " in two sources";
        }
        for (const OscMessage& c : f.components) {
          EXPECT_TRUE(alive.contains(c.i(0))) << "a component of this source is alive in it";
        }
      }
      EXPECT_EQ(where.size(), crowd.size());
    }
    const size_t name = enc.source_name(0).size();
    std::printf(
        "TUIO 2.0, limit %zu bytes: %zu sources (%zu pointers or %zu tokens per source), "
        "largest datagram %zu bytes\n",
        limit, enc.source_count(), tuio::source_capacity(tuio::Profile::Cursor, name, limit, 2),
        tuio::source_capacity(tuio::Profile::Object, name, limit, 2), largest);
    EXPECT_GT(largest, limit * 3 / 4) << "sources should be well filled";
  }
}

}  // namespace
