// server/record: the session file of --record / --replay. Tick bodies round-trip every
// command kind and carry repeated camera sets over; Recorder -> Player round-trips through a
// file; and a damaged file (wrong magic, other version, cut anywhere, any byte flipped) always
// gives an error that says what is wrong, never a crash and never a record that differs from
// the one written.

#include "throng/record/recording.hpp"

#include <unistd.h>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;
using throng::fusion::TrackObs;
using throng::fusion::TrackSet;
using throng::fusion::TrackState;
using throng::net::Command;
using throng::protocol::OperatorCommand;
using throng::protocol::OperatorOp;
using throng::record::decode_tick;
using throng::record::encode_tick;
using throng::record::Player;
using throng::record::Recorder;
using throng::record::TickRecord;

using Sequences = std::map<std::string, uint32_t, std::less<>>;
using Sets = std::map<std::string, TrackSet, std::less<>>;

// ---- Comparisons (bit-exact: a replay must see exactly the floats the session saw) --------

bool same_float(float a, float b) {
  return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
}

::testing::AssertionResult same_operator(const OperatorCommand& a, const OperatorCommand& b) {
  if (a.request_id != b.request_id || a.op != b.op || a.arg != b.arg || !same_float(a.x, b.x) ||
      !same_float(a.y, b.y) || a.text != b.text || !same_float(a.radius, b.radius) ||
      !same_float(a.value, b.value)) {
    return ::testing::AssertionFailure()
           << "operator command " << a.request_id << "/" << static_cast<int>(a.op) << " '" << a.text
           << "' differs from " << b.request_id << "/" << static_cast<int>(b.op) << " '" << b.text
           << "'";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_command(const Command& a, const Command& b) {
  if (a.index() != b.index()) {
    return ::testing::AssertionFailure() << "command kind " << a.index() << " vs " << b.index();
  }
  if (const auto* x = std::get_if<throng::net::PlayerJoined>(&a)) {
    const auto& y = std::get<throng::net::PlayerJoined>(b);
    if (x->session != y.session || x->name != y.name) {
      return ::testing::AssertionFailure() << "PlayerJoined " << x->session << " " << x->name;
    }
  } else if (const auto* l = std::get_if<throng::net::PlayerLeft>(&a)) {
    if (l->session != std::get<throng::net::PlayerLeft>(b).session) {
      return ::testing::AssertionFailure() << "PlayerLeft " << l->session;
    }
  } else if (const auto* i = std::get_if<throng::net::PlayerInput>(&a)) {
    const auto& y = std::get<throng::net::PlayerInput>(b);
    if (i->session != y.session || i->input.move_x != y.input.move_x ||
        i->input.move_y != y.input.move_y || i->input.buttons != y.input.buttons) {
      return ::testing::AssertionFailure() << "PlayerInput " << i->session;
    }
  } else if (const auto* o = std::get_if<throng::net::OperatorRequest>(&a)) {
    const auto& y = std::get<throng::net::OperatorRequest>(b);
    if (o->session != y.session) return ::testing::AssertionFailure() << "operator session";
    return same_operator(o->command, y.command);
  } else {
    return ::testing::AssertionFailure() << "TracksReceived is never part of a record";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_set(const TrackSet& a, const TrackSet& b) {
  if (a.camera != b.camera || a.sequence != b.sequence ||
      std::bit_cast<uint64_t>(a.age_s) != std::bit_cast<uint64_t>(b.age_s) ||
      a.tracks.size() != b.tracks.size()) {
    return ::testing::AssertionFailure() << "camera " << a.camera << " seq " << a.sequence << " ("
                                         << a.tracks.size() << " tracks) vs " << b.camera << " seq "
                                         << b.sequence << " (" << b.tracks.size() << " tracks)";
  }
  for (size_t k = 0; k < a.tracks.size(); ++k) {
    const TrackObs& s = a.tracks[k];
    const TrackObs& t = b.tracks[k];
    if (s.id != t.id || s.state != t.state || !same_float(s.x, t.x) || !same_float(s.y, t.y) ||
        !same_float(s.vx, t.vx) || !same_float(s.vy, t.vy)) {
      return ::testing::AssertionFailure() << "camera " << a.camera << " track " << k << " differs";
    }
  }
  return ::testing::AssertionSuccess();
}

// `expected` as written, minus the TracksReceived commands a record never holds.
::testing::AssertionResult same_record(const TickRecord& expected, const TickRecord& got) {
  if (expected.tick != got.tick || expected.state_hash != got.state_hash) {
    return ::testing::AssertionFailure()
           << "tick " << expected.tick << " hash " << std::hex << expected.state_hash << " vs tick "
           << std::dec << got.tick << " hash " << std::hex << got.state_hash;
  }
  std::vector<const Command*> kept;
  for (const Command& c : expected.inputs.commands) {
    if (!std::holds_alternative<throng::net::TracksReceived>(c)) kept.push_back(&c);
  }
  if (kept.size() != got.inputs.commands.size()) {
    return ::testing::AssertionFailure() << "tick " << expected.tick << ": " << kept.size()
                                         << " commands vs " << got.inputs.commands.size();
  }
  for (size_t k = 0; k < kept.size(); ++k) {
    if (auto r = same_command(*kept[k], got.inputs.commands[k]); !r) {
      return r << " (tick " << expected.tick << ", command " << k << ")";
    }
  }
  const auto& a = expected.inputs.tracks.cameras;
  const auto& b = got.inputs.tracks.cameras;
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure()
           << "tick " << expected.tick << ": " << a.size() << " cameras vs " << b.size();
  }
  for (size_t k = 0; k < a.size(); ++k) {
    if (auto r = same_set(a[k], b[k]); !r) return r << " (tick " << expected.tick << ")";
  }
  return ::testing::AssertionSuccess();
}

// ---- Inputs -------------------------------------------------------------------------------

OperatorCommand op(uint32_t id, OperatorOp what, int32_t arg, float x, float y, std::string text,
                   float radius, float value) {
  OperatorCommand c;
  c.request_id = id;
  c.op = what;
  c.arg = arg;
  c.x = x;
  c.y = y;
  c.text = std::move(text);
  c.radius = radius;
  c.value = value;
  return c;
}

std::vector<Command> every_command_kind() {
  std::vector<Command> c;
  c.emplace_back(throng::net::PlayerJoined{7, "alice"});
  c.emplace_back(throng::net::PlayerJoined{8, ""});  // an empty name is a name too
  c.emplace_back(throng::net::PlayerInput{7, {-32767, 12345, 0x5a}});
  c.emplace_back(throng::net::OperatorRequest{
      9, op(42, OperatorOp::SpawnAgents, 25, 3.5f, -2.25f, "", 4.5f, 0.f)});
  c.emplace_back(throng::net::OperatorRequest{
      9, op(43, OperatorOp::SetForceParam, 0, 0.f, 0.f, "relaxation_time", 0.f, 0.75f)});
  c.emplace_back(
      throng::net::OperatorRequest{9, op(44, OperatorOp::SetMode, 0, 0.f, 0.f, "herding", 0, 0)});
  c.emplace_back(throng::net::OperatorRequest{
      9, op(45, OperatorOp::MoveZone, 0, 12.125f, 7.5f, "pen_\xc3\xa9\xe4\xba\xba", 0.f, 0.f)});
  c.emplace_back(throng::net::OperatorRequest{
      9, op(46, OperatorOp::DespawnArea, -1, 1e-3f, 1e6f, "", 2.f, -0.f)});
  c.emplace_back(throng::net::PlayerLeft{8});
  return c;
}

TrackSet set(std::string camera, uint32_t sequence, double age, std::vector<TrackObs> tracks) {
  return TrackSet{std::move(camera), sequence, age, std::move(tracks)};
}

// Any bytes: player names are written as they are.
std::string random_bytes(std::mt19937& rng, size_t max_len) {
  std::uniform_int_distribution<size_t> len(0, max_len);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string s(len(rng), '\0');
  for (char& ch : s) ch = static_cast<char>(byte(rng));
  return s;
}

// Valid UTF-8: operator commands are recorded in their wire form, whose encoder makes text
// valid UTF-8; the server only ever holds commands decoded from the wire, which are.
std::string random_utf8(std::mt19937& rng, size_t max_len) {
  static const std::vector<std::string> pieces{
      "a", "Z", "_", " ", "0", "\xc3\xa9", "\xe4\xba\xba", "\xf0\x9f\x99\x82"};
  const size_t n = std::uniform_int_distribution<size_t>(0, max_len)(rng);
  std::string s;
  for (size_t k = 0; k < n; ++k) s += pieces[rng() % pieces.size()];
  return s;
}

float random_float(std::mt19937& rng) {
  switch (std::uniform_int_distribution<int>(0, 9)(rng)) {
    case 0:
      return 0.f;
    case 1:
      return -0.f;
    case 2:
      return 1e-40f;  // subnormal
    default:
      return std::uniform_real_distribution<float>(-60.f, 60.f)(rng);
  }
}

Command random_command(std::mt19937& rng) {
  const uint32_t session = std::uniform_int_distribution<uint32_t>(1, 1000)(rng);
  switch (std::uniform_int_distribution<int>(0, 4)(rng)) {
    case 0:
      return throng::net::PlayerJoined{session, random_bytes(rng, 40)};
    case 1:
      return throng::net::PlayerLeft{session};
    case 2: {
      std::uniform_int_distribution<int> axis(-32767, 32767);
      return throng::net::PlayerInput{
          session,
          {static_cast<int16_t>(axis(rng)), static_cast<int16_t>(axis(rng)),
           static_cast<uint8_t>(std::uniform_int_distribution<int>(0, 255)(rng))}};
    }
    case 3: {
      const auto what = static_cast<OperatorOp>(std::uniform_int_distribution<int>(0, 9)(rng));
      return throng::net::OperatorRequest{
          session, op(static_cast<uint32_t>(rng()), what,
                      static_cast<int32_t>(std::uniform_int_distribution<int>(-1000, 1000)(rng)),
                      random_float(rng), random_float(rng), random_utf8(rng, 30), random_float(rng),
                      random_float(rng))};
    }
    default:  // arrives by the same queue, must never reach the file
      return throng::net::TracksReceived{session, {}, 123};
  }
}

// A session of `ticks` ticks: up to 3 cameras that sometimes repeat their last set (nothing
// new from that camera this tick, only older) and sometimes send a new one.
std::vector<TickRecord> random_session(uint32_t seed, size_t ticks) {
  std::mt19937 rng(seed);
  const std::vector<std::string> names{"cam-a", "cam-b", "remote:1/east"};
  std::map<std::string, TrackSet> last;
  std::vector<TickRecord> out;
  for (size_t t = 0; t < ticks; ++t) {
    TickRecord r;
    r.tick = t;
    r.state_hash = (static_cast<uint64_t>(rng()) << 32) | rng();
    const int commands = std::uniform_int_distribution<int>(0, 4)(rng);
    for (int k = 0; k < commands; ++k) r.inputs.commands.push_back(random_command(rng));
    for (const std::string& name : names) {
      const int what = std::uniform_int_distribution<int>(0, 3)(rng);
      if (what == 0) continue;  // this camera is left out this tick
      auto it = last.find(name);
      if (what == 1 && it != last.end()) {  // the same set again, older
        it->second.age_s += 1.0 / 60.0;
        r.inputs.tracks.cameras.push_back(it->second);
        continue;
      }
      TrackSet s;
      s.camera = name;
      s.sequence = it == last.end() ? static_cast<uint32_t>(rng() % 100) : it->second.sequence + 1;
      s.age_s = std::uniform_real_distribution<double>(-0.01, 0.5)(rng);
      const int n = std::uniform_int_distribution<int>(0, 20)(rng);
      for (int k = 0; k < n; ++k) {
        s.tracks.push_back(TrackObs{static_cast<uint32_t>(rng() % 500),
                                    static_cast<TrackState>(rng() % 3), random_float(rng),
                                    random_float(rng), random_float(rng), random_float(rng)});
      }
      last[name] = s;
      r.inputs.tracks.cameras.push_back(std::move(s));
    }
    out.push_back(std::move(r));
  }
  return out;
}

// ---- Tick bodies --------------------------------------------------------------------------

TEST(RecordTick, EveryCommandKindRoundTrips) {
  TickRecord r;
  r.tick = 123456789012ull;
  r.state_hash = 0xfedcba9876543210ull;
  r.inputs.commands = every_command_kind();
  Sequences seq;
  Sets sets;
  const auto body = encode_tick(r, seq);
  auto back = decode_tick(body, sets);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(same_record(r, *back));
  EXPECT_EQ(back->inputs.commands.size(), r.inputs.commands.size());
}

TEST(RecordTick, TracksReceivedIsNotWritten) {
  TickRecord with;
  with.tick = 5;
  with.state_hash = 99;
  with.inputs.commands.emplace_back(throng::net::PlayerJoined{1, "p"});
  throng::protocol::TrackSet remote;
  remote.camera = "east";
  remote.tracks.resize(3);
  with.inputs.commands.emplace_back(throng::net::TracksReceived{2, remote, 1000});
  with.inputs.commands.emplace_back(throng::net::PlayerLeft{1});
  TickRecord without = with;
  without.inputs.commands.erase(without.inputs.commands.begin() + 1);

  Sequences s1, s2;
  const auto a = encode_tick(with, s1);
  const auto b = encode_tick(without, s2);
  EXPECT_EQ(a, b) << "a TracksReceived command left bytes in the record";
  Sets sets;
  auto back = decode_tick(a, sets);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->inputs.commands.size(), 2u);
  EXPECT_TRUE(same_record(with, *back));  // order of the others kept
}

TEST(RecordTick, RepeatedCameraSetIsCarriedOverNotRewritten) {
  const std::vector<TrackObs> a_tracks{{1, TrackState::Confirmed, 1.f, 2.f, 0.5f, -0.5f},
                                       {4, TrackState::Tentative, 10.f, 3.f, 0.f, 0.f},
                                       {9, TrackState::Lost, -1.f, 7.25f, 1.f, 1.f}};
  const std::vector<TrackObs> b1{{2, TrackState::Confirmed, 20.f, 15.f, 0.1f, 0.2f}};
  const std::vector<TrackObs> b2{{2, TrackState::Confirmed, 20.1f, 15.2f, 0.1f, 0.2f},
                                 {3, TrackState::Tentative, 5.f, 5.f, 0.f, 0.f}};
  std::vector<TickRecord> ticks(4);
  for (uint64_t t = 0; t < ticks.size(); ++t) {
    ticks[t].tick = t;
    ticks[t].state_hash = 1000 + t;
  }
  // A's set 1 stays the newest for all four ticks (ageing); B sends 5, 6, then repeats 6.
  ticks[0].inputs.tracks.cameras = {set("a", 1, 0.01, a_tracks), set("b", 5, 0.02, b1)};
  ticks[1].inputs.tracks.cameras = {set("a", 1, 0.03, a_tracks), set("b", 6, 0.00, b2)};
  ticks[2].inputs.tracks.cameras = {set("a", 1, 0.05, a_tracks), set("b", 6, 0.016, b2)};
  ticks[3].inputs.tracks.cameras = {set("b", 6, 0.033, b2), set("a", 1, 0.07, a_tracks)};

  Sequences seq;
  Sets sets;
  std::vector<std::vector<uint8_t>> bodies;
  for (const TickRecord& r : ticks) {
    bodies.push_back(encode_tick(r, seq));
    auto back = decode_tick(bodies.back(), sets);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_TRUE(same_record(r, *back));
  }
  // A fresh set writes a u16 count and 21 bytes per track (u32 id, u8 state, 4 f32); a
  // repeat writes none of them.
  Sequences fresh;
  const size_t full = encode_tick(ticks[2], fresh).size();
  EXPECT_EQ(full - bodies[2].size(), 2 * 2 + (a_tracks.size() + b2.size()) * 21);
  EXPECT_LT(bodies[3].size(), bodies[0].size());

  // A reader that never saw the set cannot make the tracks up: an error, not empty tracks.
  Sets empty;
  auto orphan = decode_tick(bodies[2], empty);
  ASSERT_FALSE(orphan);
  EXPECT_NE(orphan.error().message.find("never held"), std::string::npos) << orphan.error().message;
  EXPECT_NE(orphan.error().message.find("tick 2"), std::string::npos) << orphan.error().message;
}

TEST(RecordTick, RandomSessionsRoundTripBitExact) {
  for (uint32_t seed : {1u, 2u, 3u, 20240601u}) {
    const auto session = random_session(seed, 300);
    Sequences seq;
    Sets sets;
    for (const TickRecord& r : session) {
      const auto body = encode_tick(r, seq);
      auto back = decode_tick(body, sets);
      ASSERT_TRUE(back) << "seed " << seed << " tick " << r.tick << ": " << back.error().message;
      ASSERT_TRUE(same_record(r, *back)) << "seed " << seed;
    }
  }
}

TEST(RecordTick, ExtraOrMissingBytesAreErrors) {
  const auto session = random_session(7, 50);
  for (const TickRecord& r : session) {
    Sequences seq;
    auto body = encode_tick(r, seq);
    Sets sets;
    auto shorter = body;
    shorter.pop_back();
    EXPECT_FALSE(decode_tick(shorter, sets)) << "tick " << r.tick;
    auto longer = body;
    longer.push_back(0);
    Sets sets2;
    auto bad = decode_tick(longer, sets2);
    ASSERT_FALSE(bad) << "tick " << r.tick;
    EXPECT_NE(bad.error().message.find("malformed"), std::string::npos) << bad.error().message;
  }
}

TEST(RecordTick, GarbageNeverCrashes) {
  // Under the sanitizers this is the check that matters: any bytes, any length.
  std::mt19937 rng(11);
  Sets sets;
  int decoded = 0;
  for (int k = 0; k < 5000; ++k) {
    std::vector<uint8_t> body(std::uniform_int_distribution<size_t>(0, 300)(rng));
    for (auto& b : body) b = static_cast<uint8_t>(rng());
    decoded += decode_tick(body, sets) ? 1 : 0;
  }
  EXPECT_LT(decoded, 50);  // almost nothing random is a valid record
}

// ---- Files --------------------------------------------------------------------------------

class RecordFile : public ::testing::Test {
protected:
  void SetUp() override {
    // The damage tests write thousands of small files: in memory when the system has a tmpfs
    // (on a disk each rewrite costs milliseconds), else in the temp directory.
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) && access("/dev/shm", W_OK) == 0
                              ? fs::path("/dev/shm")
                              : fs::temp_directory_path();
    std::string pattern = (base / "throng-record-test-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  static constexpr const char* kSceneSource = "content/scenes/test.json";
  static constexpr const char* kSceneJson = R"({"name": "test", "bounds": [0, 0, 10, 10]})";

  // Writes `session` and returns the path; `header_size` and `end_size` locate its parts.
  std::string write_session(const std::vector<TickRecord>& session, uint64_t final_hash,
                            const std::string& name = "session.rec") {
    const std::string path = (dir_ / name).string();
    auto rec = Recorder::create(path, kSceneSource, kSceneJson);
    EXPECT_TRUE(rec) << rec.error().message;
    if (!rec) return path;
    for (const TickRecord& r : session) {
      EXPECT_TRUE((*rec)->write(r).ok());
    }
    EXPECT_EQ((*rec)->ticks(), session.size());
    EXPECT_TRUE((*rec)->finish(final_hash).ok());
    EXPECT_EQ((*rec)->bytes(), fs::file_size(path));
    return path;
  }

  static std::vector<uint8_t> read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  std::string write_bytes(const std::string& name, const std::vector<uint8_t>& bytes) const {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    return path;
  }

  // Bytes before the first tick record: magic, version, reserved, source, scene.
  static size_t header_size() {
    return 8 + 2 + 2 + 2 + std::string(kSceneSource).size() + 4 + std::string(kSceneJson).size();
  }
  static constexpr size_t kEndSize = 1 + 8 + 8;

  struct ReadBack {
    bool opened = false;
    std::string open_error;
    std::vector<TickRecord> records;
    bool ended = false;
    std::string error;
  };
  static ReadBack read_all(const std::string& path) {
    ReadBack out;
    auto p = Player::open(path);
    if (!p) {
      out.open_error = p.error().message;
      return out;
    }
    out.opened = true;
    for (size_t guard = 0; guard < 100000; ++guard) {
      auto r = (*p)->next();
      if (!r) break;
      out.records.push_back(std::move(*r));
    }
    EXPECT_FALSE((*p)->next()) << "next() after the end or an error returned a record";
    out.ended = (*p)->ended();
    out.error = (*p)->error();
    return out;
  }

  fs::path dir_;
};

TEST_F(RecordFile, RecorderToPlayerRoundTrip) {
  const auto session = random_session(42, 200);
  const std::string path = write_session(session, 0xabcdef);
  auto p = Player::open(path);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ((*p)->scene_source(), kSceneSource);
  EXPECT_EQ((*p)->scene_json(), kSceneJson);
  for (const TickRecord& r : session) {
    auto got = (*p)->next();
    ASSERT_TRUE(got) << "tick " << r.tick << ": " << (*p)->error();
    ASSERT_TRUE(same_record(r, *got));
  }
  EXPECT_FALSE((*p)->next());
  EXPECT_TRUE((*p)->ended());
  EXPECT_EQ((*p)->error(), "");
  EXPECT_EQ((*p)->recorded_ticks(), session.size());
  EXPECT_EQ((*p)->final_hash(), 0xabcdefu);
}

TEST_F(RecordFile, EmptySessionAndDestructorWritesTheEndRecord) {
  const std::string path = (dir_ / "dropped.rec").string();
  {
    auto rec = Recorder::create(path, kSceneSource, kSceneJson);
    ASSERT_TRUE(rec) << rec.error().message;
    TickRecord r;
    r.state_hash = 77;
    ASSERT_TRUE((*rec)->write(r).ok());
  }  // no finish(): a server stopping on an exception still leaves a readable file
  const ReadBack back = read_all(path);
  ASSERT_TRUE(back.opened) << back.open_error;
  EXPECT_EQ(back.records.size(), 1u);
  EXPECT_TRUE(back.ended) << back.error;

  const ReadBack empty = read_all(write_session({}, 5, "empty.rec"));
  ASSERT_TRUE(empty.opened) << empty.open_error;
  EXPECT_TRUE(empty.records.empty());
  EXPECT_TRUE(empty.ended) << empty.error;
}

TEST_F(RecordFile, CreateInMissingDirectoryNamesTheFile) {
  const std::string path = (dir_ / "no" / "such" / "dir" / "x.rec").string();
  auto rec = Recorder::create(path, kSceneSource, kSceneJson);
  ASSERT_FALSE(rec);
  EXPECT_NE(rec.error().message.find(path), std::string::npos) << rec.error().message;
}

TEST_F(RecordFile, MissingFileNamesTheFile) {
  const std::string path = (dir_ / "absent.rec").string();
  auto p = Player::open(path);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find(path), std::string::npos) << p.error().message;
}

TEST_F(RecordFile, WrongMagicIsNotARecording) {
  auto bytes = read_bytes(write_session(random_session(1, 3), 1));
  bytes[3] = 'X';
  const std::string path = write_bytes("magic.rec", bytes);
  const ReadBack back = read_all(path);
  ASSERT_FALSE(back.opened);
  EXPECT_NE(back.open_error.find("not a Throng recording"), std::string::npos) << back.open_error;
  EXPECT_NE(back.open_error.find(path), std::string::npos) << back.open_error;

  const ReadBack text = read_all(write_bytes("text.rec", {'{', '"', 'a', '"', '}', '\n'}));
  ASSERT_FALSE(text.opened);
  EXPECT_NE(text.open_error.find("not a Throng recording"), std::string::npos) << text.open_error;
}

TEST_F(RecordFile, OtherVersionSaysWhichVersions) {
  auto bytes = read_bytes(write_session(random_session(1, 3), 1));
  const uint16_t other = throng::record::kRecordingVersion + 1;
  bytes[8] = static_cast<uint8_t>(other & 0xff);
  bytes[9] = static_cast<uint8_t>(other >> 8);
  const ReadBack back = read_all(write_bytes("version.rec", bytes));
  ASSERT_FALSE(back.opened);
  EXPECT_NE(back.open_error.find("version " + std::to_string(other)), std::string::npos)
      << back.open_error;
  EXPECT_NE(
      back.open_error.find("reads version " + std::to_string(throng::record::kRecordingVersion)),
      std::string::npos)
      << back.open_error;
}

TEST_F(RecordFile, TruncatedHeaderIsAnErrorAtEveryLength) {
  const auto bytes = read_bytes(write_session(random_session(1, 3), 1));
  ASSERT_GT(bytes.size(), header_size());
  for (size_t n = 0; n < header_size(); ++n) {
    const ReadBack back =
        read_all(write_bytes("cut.rec", std::vector<uint8_t>(bytes.begin(), bytes.begin() + n)));
    ASSERT_FALSE(back.opened) << "cut at " << n << " of a " << header_size() << "-byte header";
    const bool says =
        back.open_error.find("truncated") != std::string::npos ||
        (n < 8 && back.open_error.find("not a Throng recording") != std::string::npos);
    EXPECT_TRUE(says) << "cut at " << n << ": " << back.open_error;
  }
}

TEST_F(RecordFile, CutAnywhereAfterTheHeaderGivesAPrefixThenAnError) {
  const auto session = random_session(5, 10);
  const auto bytes = read_bytes(write_session(session, 1));
  for (size_t n = header_size(); n < bytes.size(); ++n) {
    const ReadBack back =
        read_all(write_bytes("cut.rec", std::vector<uint8_t>(bytes.begin(), bytes.begin() + n)));
    ASSERT_TRUE(back.opened) << back.open_error;
    EXPECT_FALSE(back.ended) << "cut at " << n << " of " << bytes.size() << " read as complete";
    ASSERT_FALSE(back.error.empty()) << "cut at " << n;
    ASSERT_LE(back.records.size(), session.size());
    for (size_t k = 0; k < back.records.size(); ++k) {
      ASSERT_TRUE(same_record(session[k], back.records[k])) << "cut at " << n;
    }
    if (n == bytes.size() - kEndSize) {  // every tick there, only the end record missing
      EXPECT_EQ(back.records.size(), session.size());
      EXPECT_NE(back.error.find("cut off"), std::string::npos) << back.error;
    } else {
      EXPECT_TRUE(back.error.find("truncated") != std::string::npos ||
                  back.error.find("cut off") != std::string::npos)
          << "cut at " << n << ": " << back.error;
    }
  }
}

TEST_F(RecordFile, AnyTickByteFlippedIsAnErrorNeverAWrongRecord) {
  // A recording is evidence ("the replay equals the session"): a damaged one must be refused,
  // never replayed with other inputs.
  const auto session = random_session(9, 8);
  const auto bytes = read_bytes(write_session(session, 1));
  const size_t ticks_end = bytes.size() - kEndSize;
  size_t silent = 0;
  std::string first_silent;
  for (size_t at = header_size(); at < ticks_end; ++at) {
    for (uint8_t mask : {uint8_t{0x01}, uint8_t{0x03}, uint8_t{0x80}}) {  // 0x03: tick -> end
      auto bad = bytes;
      bad[at] ^= mask;
      const ReadBack back = read_all(write_bytes("flip.rec", bad));
      ASSERT_TRUE(back.opened) << back.open_error;
      bool wrong = back.ended;  // read to the end as if nothing happened
      for (size_t k = 0; k < back.records.size() && k < session.size(); ++k) {
        wrong = wrong || !same_record(session[k], back.records[k]);
      }
      if (wrong) {
        if (silent++ == 0) {
          first_silent = "byte " + std::to_string(at) + " ^ " + std::to_string(mask);
        }
      } else {
        EXPECT_FALSE(back.error.empty());
      }
    }
  }
  EXPECT_EQ(silent, 0u) << "flips read back as a different record or a complete file, first "
                        << first_silent;
}

}  // namespace
