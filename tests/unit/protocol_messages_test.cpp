// Control frames and UDP packets: every message survives a round trip, and every malformed
// input is refused with the documented reason instead of crashing or being half-accepted.

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <set>
#include <string_view>

#include "throng/protocol/bytes.hpp"
#include "throng/protocol/control.hpp"
#include "throng/protocol/operator_names.hpp"
#include "throng/protocol/packet.hpp"

namespace throng::protocol {
namespace {

Welcome sample_welcome() {
  Welcome w;
  w.session_id = 0xA1B2C3D4;
  w.role = Role::Player;
  w.tick_rate = 60;
  w.snapshot_rate = 30;
  w.udp_port = 40123;
  w.encrypted = true;
  w.budget_bps = 2'000'000;
  w.token_expiry_unix_ms = 1'900'000'000'123ull;
  for (size_t i = 0; i < w.token.size(); ++i) w.token[i] = static_cast<uint8_t>(i * 7);
  for (size_t i = 0; i < w.session_key.size(); ++i)
    w.session_key[i] = static_cast<uint8_t>(255 - i);
  w.scene.name = "plaza";
  w.scene.min_x = -1.5f;
  w.scene.min_y = 0;
  w.scene.max_x = 80;
  w.scene.max_y = 60.25f;
  w.scene.walls = {{0, 0, 80, 0}, {80, 0, 80, 60.25f}};
  w.scene.zones = {{"fountain", 30, 20, 40, 30}};
  w.scene.teams = {{1, "red", 0xFF0000}, {2, "blue", 0x0000FF}};
  return w;
}

template <class M>
M round_trip(const M& m) {
  const auto frame = encode_frame(m);
  FrameParser p;
  p.feed(frame);
  auto got = p.next();
  EXPECT_TRUE(got.has_value());
  EXPECT_TRUE(got->has_value()) << drop_name(got->error());
  EXPECT_FALSE(p.next().has_value());
  return std::get<M>(**got);
}

TEST(ControlFrames, EveryMessageRoundTrips) {
  Hello h{kProtocolVersion, Role::Operator, "alice", "s3cret"};
  auto h2 = round_trip(h);
  EXPECT_EQ(h2.version, h.version);
  EXPECT_EQ(h2.role, h.role);
  EXPECT_EQ(h2.name, h.name);
  EXPECT_EQ(h2.credentials, h.credentials);

  const Welcome w = sample_welcome();
  const Welcome w2 = round_trip(w);
  EXPECT_EQ(w2.session_id, w.session_id);
  EXPECT_EQ(w2.role, w.role);
  EXPECT_EQ(w2.udp_port, w.udp_port);
  EXPECT_EQ(w2.encrypted, w.encrypted);
  EXPECT_EQ(w2.budget_bps, w.budget_bps);
  EXPECT_EQ(w2.token_expiry_unix_ms, w.token_expiry_unix_ms);
  EXPECT_EQ(w2.token, w.token);
  EXPECT_EQ(w2.session_key, w.session_key);
  EXPECT_EQ(w2.scene.name, w.scene.name);
  EXPECT_EQ(w2.scene.max_y, w.scene.max_y);
  ASSERT_EQ(w2.scene.walls.size(), 2u);
  EXPECT_EQ(w2.scene.walls[1].by, 60.25f);
  ASSERT_EQ(w2.scene.zones.size(), 1u);
  EXPECT_EQ(w2.scene.zones[0].name, "fountain");
  ASSERT_EQ(w2.scene.teams.size(), 2u);
  EXPECT_EQ(w2.scene.teams[1].color_rgb, 0x0000FFu);

  auto r = round_trip(Reject{RejectCode::VersionMismatch, "protocol version 2 not supported"});
  EXPECT_EQ(r.code, RejectCode::VersionMismatch);
  EXPECT_EQ(r.reason, "protocol version 2 not supported");

  auto e = round_trip(Event{EventKind::Score, 1234, 99, -7, "goal"});
  EXPECT_EQ(e.kind, EventKind::Score);
  EXPECT_EQ(e.tick, 1234u);
  EXPECT_EQ(e.agent_id, 99u);
  EXPECT_EQ(e.value, -7);
  EXPECT_EQ(e.text, "goal");

  auto c = round_trip(OperatorCommand{5, OperatorOp::SpawnAgents, 40, 1.5f, -2.25f, "x"});
  EXPECT_EQ(c.request_id, 5u);
  EXPECT_EQ(c.op, OperatorOp::SpawnAgents);
  EXPECT_EQ(c.arg, 40);
  EXPECT_EQ(c.x, 1.5f);
  EXPECT_EQ(c.y, -2.25f);
  OperatorCommand zone{6, OperatorOp::MoveZone, 0, 3.5f, 4.25f, "fountain"};
  zone.radius = 2.5f;
  zone.value = -0.75f;
  auto z = round_trip(zone);
  EXPECT_EQ(z.op, OperatorOp::MoveZone);
  EXPECT_EQ(z.radius, 2.5f);
  EXPECT_EQ(z.value, -0.75f);
  EXPECT_EQ(z.text, "fountain");
  auto relearn = round_trip(OperatorCommand{7, OperatorOp::RelearnBackground, 0, 0, 0, "floor"});
  EXPECT_EQ(relearn.op, OperatorOp::RelearnBackground);
  EXPECT_EQ(relearn.text, "floor");

  TrackSet t{"cam-a", 17, 1'700'000'000'123'456ull, {}};
  t.tracks = {{3, TrackState::Confirmed, 1.5f, 2.5f, 0.25f, -1.0f},
              {9, TrackState::Lost, -4.0f, 0.0f, 0.0f, 0.0f}};
  EXPECT_EQ(round_trip(t), t);

  auto o = round_trip(OperatorResult{5, true, "spawned 40"});
  EXPECT_TRUE(o.ok);
  EXPECT_EQ(o.message, "spawned 40");

  ServerStats s;
  s.ticks = 1ull << 40;
  s.late_ticks = 3;
  s.tick_ms_p50 = 1.25f;
  s.tick_ms_p99 = 9.5f;
  s.clients = 1000;
  s.bytes_out = 123456789;
  for (size_t i = 0; i < kDropCount; ++i) s.drops[i] = i * 11 + 1;
  auto s2 = round_trip(s);
  EXPECT_EQ(s2.ticks, s.ticks);
  EXPECT_EQ(s2.tick_ms_p99, s.tick_ms_p99);
  EXPECT_EQ(s2.clients, s.clients);
  EXPECT_EQ(s2.bytes_out, s.bytes_out);
  EXPECT_EQ(s2.drops, s.drops);

  auto b = round_trip(Bye{ByeReason::SlowReader, "queue full"});
  EXPECT_EQ(b.reason, ByeReason::SlowReader);
  EXPECT_EQ(b.text, "queue full");
}

TEST(ControlFrames, ParserReassemblesFramesSplitAnywhere) {
  std::vector<uint8_t> stream;
  for (int i = 0; i < 20; ++i) {
    const auto f = encode_frame(Event{EventKind::Notice, static_cast<uint32_t>(i), 0, 0, "n"});
    stream.insert(stream.end(), f.begin(), f.end());
  }
  std::mt19937 rng(7);
  FrameParser p;
  uint32_t next_tick = 0;
  for (size_t pos = 0; pos < stream.size();) {
    const size_t n = std::min<size_t>(stream.size() - pos, 1 + rng() % 9);
    p.feed(std::span(stream).subspan(pos, n));
    pos += n;
    while (auto m = p.next()) {
      ASSERT_TRUE(m->has_value());
      EXPECT_EQ(std::get<Event>(**m).tick, next_tick++);
    }
  }
  EXPECT_EQ(next_tick, 20u);
  EXPECT_EQ(p.buffered(), 0u);
}

TEST(ControlFrames, OversizedLengthBreaksTheStream) {
  FrameParser p(1000);
  std::vector<uint8_t> f = {0xE9, 0x03, 0, 0, 1};  // 1001 > cap
  p.feed(f);
  auto m = p.next();
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->error(), Drop::Oversized);
  EXPECT_TRUE(p.broken());
  p.feed(encode_frame(Bye{}));
  EXPECT_FALSE(p.next().has_value());  // nothing after a broken length is trusted
}

TEST(ControlFrames, BadFramesAreSkippedAndTheNextOneIsRead) {
  std::vector<uint8_t> stream = {1, 0, 0, 0, 0x7F};  // unknown type
  auto bye = encode_frame(Bye{ByeReason::Normal, "ok"});
  std::vector<uint8_t> trailing = bye;  // Bye with one byte too many
  trailing.push_back(0);
  trailing[0] = static_cast<uint8_t>(trailing[0] + 1);
  std::vector<uint8_t> empty = {0, 0, 0, 0};
  for (auto* f : {&trailing, &empty, &bye}) stream.insert(stream.end(), f->begin(), f->end());
  FrameParser p;
  p.feed(stream);
  EXPECT_EQ(p.next()->error(), Drop::BadType);
  EXPECT_EQ(p.next()->error(), Drop::BadValue);
  EXPECT_EQ(p.next()->error(), Drop::Truncated);
  auto m = p.next();
  ASSERT_TRUE(m->has_value());
  EXPECT_EQ(std::get<Bye>(**m).text, "ok");
  EXPECT_FALSE(p.broken());
}

TEST(ControlFrames, EveryTruncationOfEveryMessageIsRefused) {
  const std::vector<ControlMessage> all = {
      Hello{kProtocolVersion, Role::Player, "bob", ""},
      sample_welcome(),
      Reject{RejectCode::ServerFull, "full"},
      Event{EventKind::ModeChange, 1, 2, 3, "m"},
      OperatorCommand{1, OperatorOp::Pause, 0, 0, 0, ""},
      OperatorResult{1, false, "no"},
      ServerStats{},
      Bye{},
      TrackSet{"c", 1, 2, {{1, TrackState::Tentative, 1, 2, 3, 4}}}};
  for (const auto& m : all) {
    const auto f = encode_frame(m);
    const std::span<const uint8_t> body(f.data() + 4, f.size() - 4);
    ASSERT_TRUE(decode_message(body).has_value());
    for (size_t n = 0; n < body.size(); ++n) {
      auto r = decode_message(body.first(n));
      EXPECT_FALSE(r.has_value()) << "type " << int(body[0]) << " cut at " << n;
      if (!r) {
        EXPECT_EQ(r.error(), Drop::Truncated);
      }
    }
  }
}

TEST(ControlFrames, OutOfRangeFieldsAreBadValues) {
  auto set_byte = [](ControlMessage m, size_t offset, uint8_t v) {
    auto f = encode_frame(m);
    f[4 + 1 + offset] = v;
    return decode_message(std::span(f).subspan(4));
  };
  EXPECT_EQ(set_byte(Hello{}, 2, 4).error(), Drop::BadValue);             // role 4
  EXPECT_TRUE(set_byte(Hello{}, 2, 3).has_value());                       // role 3: vision
  EXPECT_EQ(set_byte(Reject{}, 0, 9).error(), Drop::BadValue);            // code 9
  EXPECT_EQ(set_byte(Event{}, 0, 12).error(), Drop::BadValue);            // kind 12
  EXPECT_TRUE(set_byte(Event{}, 0, 11).has_value());                      // kind 11: ExitFlow
  EXPECT_EQ(set_byte(Bye{}, 0, 5).error(), Drop::BadValue);               // reason 5
  EXPECT_EQ(set_byte(OperatorResult{}, 4, 2).error(), Drop::BadValue);    // bool 2
  EXPECT_EQ(set_byte(OperatorCommand{}, 4, 11).error(), Drop::BadValue);  // op 11
  EXPECT_TRUE(set_byte(OperatorCommand{}, 4, 10).has_value());            // op 10: relearn
  EXPECT_EQ(set_byte(sample_welcome(), 11, 2).error(), Drop::BadValue);   // encrypted 2
  EXPECT_EQ(set_byte(Bye{ByeReason::Normal, "ab"}, 3, 0xFF).error(), Drop::BadValue);  // UTF-8
  OperatorCommand nan_cmd;
  nan_cmd.x = std::numeric_limits<float>::quiet_NaN();
  const auto nan_frame = encode_frame(nan_cmd);
  EXPECT_EQ(decode_message(std::span(nan_frame).subspan(4)).error(), Drop::BadValue);
  OperatorCommand inf_radius;
  inf_radius.radius = std::numeric_limits<float>::infinity();
  const auto inf_frame = encode_frame(inf_radius);
  EXPECT_EQ(decode_message(std::span(inf_frame).subspan(4)).error(), Drop::BadValue);
}

// TrackSet body: camera str (2 + n), sequence u32, capture u64, count u16, then 21 bytes per
// track: id u32, state u8, x y vx vy f32.
TEST(ControlFrames, BadTrackSetsAreRefused) {
  const TrackSet one{"", 1, 2, {{7, TrackState::Confirmed, 1, 2, 3, 4}}};
  const size_t track0 = 2 + 4 + 8 + 2;
  auto f = encode_frame(one);
  f[4 + 1 + track0 + 4] = 3;  // state 3
  EXPECT_EQ(decode_message(std::span(f).subspan(4)).error(), Drop::BadValue);
  for (size_t field = 0; field < 4; ++field) {
    TrackSet bad = one;
    float* const fs[] = {&bad.tracks[0].x, &bad.tracks[0].y, &bad.tracks[0].vx, &bad.tracks[0].vy};
    *fs[field] = field % 2 == 0 ? std::numeric_limits<float>::quiet_NaN()
                                : -std::numeric_limits<float>::infinity();
    const auto bf = encode_frame(bad);
    EXPECT_EQ(decode_message(std::span(bf).subspan(4)).error(), Drop::BadValue) << field;
  }
  // A count above kMaxTracks is a bad value even when the bytes are there; a count beyond
  // the bytes is truncated before anything is allocated.
  TrackSet full{"", 0, 0, std::vector<TrackInfo>(kMaxTracks)};
  auto ff = encode_frame(full);
  const size_t count_at = 4 + 1 + 2 + 4 + 8;
  EXPECT_TRUE(decode_message(std::span(ff).subspan(4)).has_value());
  ff[count_at] = static_cast<uint8_t>((kMaxTracks + 1) & 0xFF);
  ff[count_at + 1] = static_cast<uint8_t>((kMaxTracks + 1) >> 8);
  EXPECT_EQ(decode_message(std::span(ff).subspan(4)).error(), Drop::BadValue);
  auto short_frame = encode_frame(one);
  short_frame[count_at] = 2;
  EXPECT_EQ(decode_message(std::span(short_frame).subspan(4)).error(), Drop::Truncated);
  // The encoder cuts to kMaxTracks rather than writing a frame its decoder refuses.
  TrackSet over{"", 0, 0, std::vector<TrackInfo>(kMaxTracks + 5)};
  EXPECT_EQ(round_trip(over).tracks.size(), kMaxTracks);
}

// Every op that decodes has a name of its own, and the name finds the op again: the server's
// log and throng-operator's subcommands use them.
TEST(OperatorNames, EveryOpHasOneNameThatFindsItAgain) {
  std::set<std::string_view> names;
  for (uint8_t v = 0; v < kOperatorOpCount; ++v) {
    const auto op = static_cast<OperatorOp>(v);
    const std::string_view name = operator_op_name(op);
    EXPECT_NE(name, "unknown") << int{v};
    EXPECT_TRUE(names.insert(name).second) << name << " twice";
    EXPECT_EQ(operator_op_from_name(name), op) << name;
  }
  EXPECT_EQ(operator_op_name(OperatorOp::RelearnBackground), "relearn-background");
  EXPECT_EQ(operator_op_name(static_cast<OperatorOp>(kOperatorOpCount)), "unknown");
  EXPECT_FALSE(operator_op_from_name("unknown"));
  EXPECT_FALSE(operator_op_from_name("Pause"));
  EXPECT_FALSE(operator_op_from_name(""));
}

// Property: random TrackSets and OperatorCommands (every op, finite floats of any magnitude,
// any id and state) come back exactly.
TEST(ControlFrames, RandomTrackSetsAndCommandsRoundTrip) {
  std::mt19937 g(6);
  auto u32 = [&] { return static_cast<uint32_t>(g()); };
  auto f32 = [&] {
    std::uniform_real_distribution<float> d(-1e6f, 1e6f);
    return g() % 8 == 0 ? 0.0f : d(g);
  };
  for (int round = 0; round < 200; ++round) {
    TrackSet t;
    t.camera = std::string(g() % (kMaxNameBytes + 1), static_cast<char>('a' + g() % 26));
    t.sequence = u32();
    t.capture_unix_us = (uint64_t{u32()} << 32) | u32();
    t.tracks.resize(g() % 40);
    for (TrackInfo& k : t.tracks) {
      k = {u32(), static_cast<TrackState>(g() % 3), f32(), f32(), f32(), f32()};
    }
    ASSERT_EQ(round_trip(t), t) << round;
    const auto op = static_cast<OperatorOp>(g() % kOperatorOpCount);
    OperatorCommand c{u32(), op,    static_cast<int32_t>(u32()),
                      f32(), f32(), std::string(g() % 20, 'z')};
    c.radius = f32();
    c.value = f32();
    const OperatorCommand c2 = round_trip(c);
    EXPECT_EQ(c2.request_id, c.request_id);
    EXPECT_EQ(c2.op, c.op);
    EXPECT_EQ(c2.arg, c.arg);
    EXPECT_EQ(c2.x, c.x);
    EXPECT_EQ(c2.y, c.y);
    EXPECT_EQ(c2.radius, c.radius);
    EXPECT_EQ(c2.value, c.value);
    EXPECT_EQ(c2.text, c.text);
  }
}

TEST(ControlFrames, HelloOfAnotherVersionStillYieldsItsVersion) {
  // Version 1 (and a made-up 9): the rest is not read, whatever its layout.
  for (const uint8_t v : {uint8_t{1}, uint8_t{9}}) {
    std::vector<uint8_t> body = {1, v, 0x00, 0xDE, 0xAD};
    auto m = decode_message(body);
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(std::get<Hello>(*m).version, v);
  }
}

TEST(ControlFrames, LongAndInvalidStringsAreCutAndCleanedByTheEncoder) {
  Hello h;
  h.name = std::string(100, 'a') + "\xC3\xA9";
  h.credentials = "ok\xFF";
  auto h2 = round_trip(h);
  EXPECT_EQ(h2.name, std::string(kMaxNameBytes, 'a'));
  EXPECT_EQ(h2.credentials, "ok?");
  Hello cut;
  cut.name = std::string(kMaxNameBytes - 1, 'b') + "\xC3\xA9";  // é would straddle the limit
  EXPECT_EQ(round_trip(cut).name, std::string(kMaxNameBytes - 1, 'b'));
}

TEST(ControlFrames, WelcomeCountsLargerThanTheFrameAreTruncatedNotAllocated) {
  auto f = encode_frame(sample_welcome());
  // Wall count follows: 4+1+2+2+2+1+4+8+76+32 fixed, then name (2+5), then 16 bytes of bounds.
  const size_t wall_count = 1 + 132 + 7 + 16;
  f[4 + wall_count] = 0xFF;
  f[4 + wall_count + 1] = 0xFF;
  EXPECT_EQ(decode_message(std::span(f).subspan(4)).error(), Drop::Truncated);
}

SessionKey key_of(uint8_t seed) {
  SessionKey k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(seed + i);
  return k;
}

TEST(Packets, HeaderIsReadAndChecked) {
  const auto d = write_client_disconnect(key_of(1), 77, 5);
  auto h = read_header(d);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->type, PacketType::Disconnect);
  EXPECT_EQ(h->session_id, 77u);
  EXPECT_EQ(h->packet, 5u);
  EXPECT_EQ(read_header(std::span(d).first(12)).error(), Drop::Truncated);
  std::vector<uint8_t> big(kMaxDatagramBytes + 1, 4);
  EXPECT_EQ(read_header(big).error(), Drop::Oversized);
  for (uint8_t t : {uint8_t{0}, uint8_t{7}, uint8_t{255}}) {
    auto bad = d;
    bad[0] = t;
    EXPECT_EQ(read_header(bad).error(), Drop::BadType);
  }
}

TEST(Packets, MacCoversEveryByte) {
  const auto k = key_of(3);
  ClientUpdate u;
  u.has_ack = true;
  u.ack = 9;
  const auto d = write_client_update(k, 1, 2, u);
  EXPECT_TRUE(verify_mac(k, d));
  EXPECT_FALSE(verify_mac(key_of(4), d));
  for (size_t i = 0; i < d.size(); ++i) {
    auto bad = d;
    bad[i] ^= 0x01;
    EXPECT_FALSE(verify_mac(k, bad)) << "byte " << i;
  }
  EXPECT_FALSE(verify_mac(k, std::span(d).first(kHeaderBytes + kMacBytes - 1)));
}

TEST(Packets, ConnectRequestIsFixedSizeAndChallengeIsSmaller) {
  const auto k = key_of(5);
  std::array<uint8_t, kTokenBytes> token{};
  for (size_t i = 0; i < token.size(); ++i) token[i] = static_cast<uint8_t>(i + 1);
  const auto req = write_connect_request(k, 10, 1, token);
  EXPECT_EQ(req.size(), kConnectRequestBytes);
  EXPECT_TRUE(verify_mac(k, req));
  auto t = read_connect_request(req);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(*t, token);
  auto padded = req;
  padded[kHeaderBytes + kTokenBytes + 3] = 1;
  EXPECT_EQ(read_connect_request(padded).error(), Drop::BadValue);
  EXPECT_EQ(read_connect_request(std::span(req).first(200)).error(), Drop::Truncated);

  Cookie cookie{};
  cookie[0] = 0xAB;
  const auto ch = write_challenge(k, 10, 1, cookie);
  EXPECT_LT(ch.size(), req.size());
  auto c = read_challenge(k, ch);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(*c, cookie);
  EXPECT_EQ(read_challenge(key_of(6), ch).error(), Drop::BadMac);
  EXPECT_EQ(read_challenge(k, req).error(), Drop::BadType);

  const auto resp = write_challenge_response(k, 10, 2, cookie);
  EXPECT_TRUE(verify_mac(k, resp));
  EXPECT_EQ(*read_challenge_response(resp), cookie);
  EXPECT_EQ(read_challenge_response(ch).error(), Drop::BadType);
}

TEST(Packets, ClientUpdateRoundTripsInEveryCombination) {
  const auto k = key_of(8);
  for (int mask = 0; mask < 8; ++mask) {
    ClientUpdate u;
    if (mask & 1) {
      u.has_ack = true;
      u.ack = 0xFFFE;
      u.ack_bits = 0x80000001u;
    }
    if (mask & 2) u.input = ClientInput{-32767, 12000, 5};
    if (mask & 4) u.viewport = Viewport{-1, 2, 30.5f, 40};
    const auto d = write_client_update(k, 3, 1000 + mask, u);
    ASSERT_LE(d.size(), kMaxDatagramBytes);
    auto r = read_client_update(d);
    ASSERT_TRUE(r.has_value()) << mask;
    EXPECT_EQ(r->has_ack, u.has_ack);
    EXPECT_EQ(r->ack, u.ack);
    EXPECT_EQ(r->ack_bits, u.ack_bits);
    ASSERT_EQ(r->input.has_value(), u.input.has_value());
    if (u.input) {
      EXPECT_EQ(r->input->move_x, u.input->move_x);
      EXPECT_EQ(r->input->buttons, u.input->buttons);
    }
    ASSERT_EQ(r->viewport.has_value(), u.viewport.has_value());
    if (u.viewport) {
      EXPECT_EQ(r->viewport->max_x, 30.5f);
    }
  }
}

TEST(Packets, MalformedClientUpdatesAreRefused) {
  const auto k = key_of(9);
  ClientUpdate u;
  u.viewport = Viewport{0, 0, 1, 1};
  auto d = write_client_update(k, 3, 1, u);
  auto flags = d;
  flags[kHeaderBytes] |= 0x08;
  EXPECT_EQ(read_client_update(flags).error(), Drop::BadValue);
  auto inverted = write_client_update(k, 3, 1, ClientUpdate{false, 0, 0, {}, Viewport{2, 0, 1, 1}});
  EXPECT_EQ(read_client_update(inverted).error(), Drop::BadValue);
  auto nan =
      write_client_update(k, 3, 1, ClientUpdate{false, 0, 0, {}, Viewport{0, 0, std::nanf(""), 1}});
  EXPECT_EQ(read_client_update(nan).error(), Drop::BadValue);
  std::vector<uint8_t> cut(d.begin(), d.end() - 3);  // the MAC is where the body should be
  EXPECT_EQ(read_client_update(cut).error(), Drop::Truncated);
  auto longer = d;
  longer.insert(longer.begin() + kHeaderBytes + 1, uint8_t{0});
  EXPECT_EQ(read_client_update(longer).error(), Drop::BadValue);
}

TEST(Packets, SnapshotHeaderPlainAndSealed) {
  const auto k = key_of(11);
  SnapshotPacketHeader h{42, 1ull << 33, 0xFFFF, 7, 99};
  const std::vector<uint8_t> part = {1, 2, 3, 4, 5};
  const auto hdr = write_snapshot_header(h);
  std::vector<uint8_t> plain(hdr.begin(), hdr.end());
  plain.insert(plain.end(), part.begin(), part.end());
  auto p = read_snapshot_packet(plain, k, false);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->header.session_id, 42u);
  EXPECT_EQ(p->header.packet, 1ull << 33);
  EXPECT_EQ(p->header.seq, 0xFFFF);
  EXPECT_EQ(p->header.baseline_seq, 7);
  EXPECT_EQ(p->header.ack_packet, 99u);
  EXPECT_EQ(p->part, part);
  EXPECT_EQ(read_snapshot_packet(std::span(plain).first(kSnapshotHeaderBytes), k, false).error(),
            Drop::Truncated);

  const auto sealed = write_sealed_snapshot(k, h, part);
  EXPECT_EQ(sealed.size(), kSnapshotHeaderBytes + part.size() + kAeadTagBytes);
  auto s = read_snapshot_packet(sealed, k, true);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->part, part);
  EXPECT_EQ(s->header.seq, 0xFFFF);
  for (size_t i = 0; i < sealed.size(); ++i) {
    auto bad = sealed;
    bad[i] ^= 0x40;
    auto r = read_snapshot_packet(bad, k, true);
    EXPECT_FALSE(r.has_value()) << "byte " << i;
  }
  EXPECT_EQ(read_snapshot_packet(sealed, key_of(12), true).error(), Drop::BadMac);
}

TEST(Bytes, ReaderFailsPastTheEndAndReturnsZero) {
  const std::vector<uint8_t> b = {1, 2, 3};
  ByteReader r(b);
  EXPECT_EQ(r.u16(), 0x0201);
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.u16(), 0);
  EXPECT_TRUE(r.failed());
  EXPECT_EQ(r.u8(), 0);  // stays failed
  std::vector<uint8_t> out;
  ByteWriter w(out);
  w.u64(0x0102030405060708ull);
  w.f32(-2.5f);
  w.str("hé");
  ByteReader r2(out);
  EXPECT_EQ(r2.u64(), 0x0102030405060708ull);
  EXPECT_EQ(r2.f32(), -2.5f);
  EXPECT_EQ(r2.str(2), "");  // 3 bytes > max 2
  EXPECT_TRUE(r2.failed());
  EXPECT_EQ(out[0], 0x08);  // little-endian
}

}  // namespace
}  // namespace throng::protocol
