// Snapshot files: round trip, and every kind of bad file refused with the path and the reason.

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstring>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "throng/render/snapshot_file.hpp"

namespace throng::render {
namespace {

namespace fs = std::filesystem;

class SnapshotFileTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("throng_render_snapshot_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // The message of the RenderError reading `p` throws (fails the test when none is thrown).
  static std::string error_of(const std::string& p) {
    try {
      read_snapshot_file(p);
    } catch (const RenderError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error reading " << p;
    return "";
  }
  fs::path dir_;
};

SnapshotFile sample(std::size_t agents) {
  SnapshotFile s;
  s.tick = 123456;
  s.mode = "herding";
  s.plan.name = "plaza";
  s.plan.min_x = -1.5f;
  s.plan.max_x = 40;
  s.plan.max_y = 30.25f;
  s.plan.walls = {{1, 2, 3, 4}, {18.5f, 13, 21.5f, 13}};
  s.plan.zones = {{"capture: west pen", 1, 20, 6, 27}, {"north exit", 18, 29, 22, 30}};
  s.plan.teams = {{1, "Orange", 0xE69F00}, {255, "Sky", 0x56B4E9}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-5, 45);
  for (std::size_t i = 0; i < agents; ++i) {
    AgentInstance a;
    a.id = static_cast<uint32_t>(i * 7919u + 1);
    a.x = u(rng);
    a.y = u(rng);
    a.heading = u(rng) / 7;
    a.kind = static_cast<uint8_t>(i % 3);
    a.team = static_cast<uint8_t>(i % 5 == 0 ? 1 : 0);
    a.flags = static_cast<uint8_t>(i % 16);
    a.mark = static_cast<uint8_t>(i % 4);
    s.agents.push_back(a);
  }
  return s;
}

// A valid file as text, with `agents` replaced by the given JSON.
std::string with_agents(const std::string& agents) {
  return R"({"format": "throng-snapshot", "version": 1, "tick": 5, "mode": "",
             "plan": {"name": "p", "bounds": {"min": [0, 0], "max": [10, 10]},
                      "walls": [], "zones": [], "teams": []},
             "agents": )" +
         agents + "}";
}

TEST_F(SnapshotFileTest, RoundTripIsExact) {
  const SnapshotFile s = sample(1000);
  const std::string p = path("s.json");
  write_snapshot_file(p, s);
  const SnapshotFile r = read_snapshot_file(p);
  EXPECT_EQ(r.tick, s.tick);
  EXPECT_EQ(r.mode, s.mode);
  EXPECT_EQ(r.plan.name, s.plan.name);
  EXPECT_EQ(r.plan.min_x, s.plan.min_x);
  EXPECT_EQ(r.plan.max_y, s.plan.max_y);
  ASSERT_EQ(r.plan.walls.size(), 2u);
  EXPECT_EQ(r.plan.walls[1].ax, 18.5f);
  ASSERT_EQ(r.plan.zones.size(), 2u);
  EXPECT_EQ(r.plan.zones[0].name, "capture: west pen");
  EXPECT_EQ(r.plan.zones[1].max_y, 30);
  ASSERT_EQ(r.plan.teams.size(), 2u);
  EXPECT_EQ(r.plan.teams[1].id, 255);
  EXPECT_EQ(r.plan.teams[1].color_rgb, 0x56B4E9u);
  ASSERT_EQ(r.agents.size(), s.agents.size());
  for (std::size_t i = 0; i < s.agents.size(); ++i)
    ASSERT_EQ(std::memcmp(&r.agents[i], &s.agents[i], sizeof(AgentInstance)), 0) << "agent " << i;
  // Empty is fine too.
  write_snapshot_file(p, SnapshotFile{});
  EXPECT_TRUE(read_snapshot_file(p).agents.empty());
}

TEST_F(SnapshotFileTest, NamesThatAreNotUtf8AreWrittenReplaced) {
  SnapshotFile s = sample(1);
  s.plan.name = "bad \xFF name";
  const std::string p = path("utf8.json");
  write_snapshot_file(p, s);
  EXPECT_EQ(read_snapshot_file(p).plan.name, "bad \xEF\xBF\xBD name");  // U+FFFD
}

TEST_F(SnapshotFileTest, HundredThousandAgentsStayAFewMegabytes) {
  const std::string p = path("big.json");
  write_snapshot_file(p, sample(100'000));
  EXPECT_LT(fs::file_size(p), 6u << 20);  // floats in their shortest form
  EXPECT_EQ(read_snapshot_file(p).agents.size(), 100'000u);
}

TEST_F(SnapshotFileTest, MissingFileNamesThePath) {
  const std::string p = path("nope.json");
  const std::string e = error_of(p);
  EXPECT_NE(e.find(p), std::string::npos) << e;
  EXPECT_NE(e.find("No such file"), std::string::npos) << e;
}

TEST_F(SnapshotFileTest, TruncatedJsonIsRefused) {
  const std::string p = path("cut.json");
  write_snapshot_file(p, sample(50));
  const auto size = fs::file_size(p);
  for (const auto keep : {size / 2, size - 3, std::uintmax_t{1}, std::uintmax_t{0}}) {
    write_snapshot_file(p, sample(50));
    fs::resize_file(p, keep);
    const std::string e = error_of(p);
    EXPECT_NE(e.find(p), std::string::npos) << e;
    EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  }
}

TEST_F(SnapshotFileTest, WrongTypesAndValuesNameTheField) {
  const std::pair<std::string, std::string> cases[] = {
      {with_agents(R"([[1, "x", 2, 0, 0, 0, 0, 0]])"), "agents[0][1]: not a number"},
      {with_agents(R"([[1, 2, 3, 0, 3, 0, 0, 0]])"), "agents[0][4]: 3 is over the maximum 2"},
      {with_agents(R"([[1, 2, 3, 0, 0, 256, 0, 0]])"), "agents[0][5]: 256 is over the maximum"},
      {with_agents(R"([[-1, 2, 3, 0, 0, 0, 0, 0]])"), "agents[0][0]: not a non-negative integer"},
      {with_agents(R"([[1, 2, 3, 0, 0, 0, 0.5, 0]])"), "agents[0][6]: not a non-negative integer"},
      {with_agents(R"([[1, 2e30, 3, 0, 0, 0, 0, 0]])"), "agents[0][1]: not a finite number"},
      {with_agents(R"([[1, 2, 3]])"), "agents[0]: has 3 elements, not 8"},
      {with_agents(R"({"a": 1})"), "agents: not an array"},
      {with_agents(R"([0, [1, 2, 3, 0, 0, 0, 0, 0]])"), "agents[0]: not an array"},
      {R"([1, 2])", "not a JSON object"},
      {R"({"format": "other", "version": 1})", "format: not \"throng-snapshot\""},
      {R"({"format": "throng-snapshot", "version": 2})", "version: 2 (this build reads 1)"},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": ""})", "missing \"plan\""},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": 7})",
       "mode: not a string"},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": "", "agents": [],
          "plan": {"name": "p", "bounds": {"min": [0, 0], "max": [10]}, "walls": [],
                   "zones": [], "teams": []}})",
       "plan.bounds.max: has 1 elements, not 2"},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": "", "agents": [],
          "plan": {"name": "p", "bounds": {"min": [0, 0], "max": [10, 10]}, "walls": [],
                   "zones": [], "teams": [{"id": 1, "name": "a", "color": "red"}]}})",
       "plan.teams[0].color: not a colour"},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": "", "agents": [],
          "plan": {"name": "p", "bounds": {"min": [0, 0], "max": [10, 10]}, "walls": [],
                   "zones": [], "teams": [{"id": 0, "name": "a", "color": "#000000"}]}})",
       "plan.teams[0].id: 0"},
      {R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": "", "agents": [],
          "plan": {"name": "p", "bounds": {"min": [0, 0], "max": [10, 10]},
                   "walls": [[0, 0, 1]], "zones": [], "teams": []}})",
       "plan.walls[0]: has 3 elements, not 4"},
  };
  int n = 0;
  for (const auto& [text, want] : cases) {
    const std::string p = write("bad" + std::to_string(n++) + ".json", text);
    const std::string e = error_of(p);
    EXPECT_NE(e.find(p), std::string::npos) << e;
    EXPECT_NE(e.find(want), std::string::npos) << "want \"" << want << "\" in: " << e;
  }
}

TEST_F(SnapshotFileTest, AbsurdCountsAreRefused) {
  // Over the team and wall limits (small files); over the byte limit (a sparse file, refused
  // before it is read).
  std::string teams = "[";
  for (int i = 0; i < 256; ++i)
    teams += std::string(i ? "," : "") + R"({"id": 1, "name": "t", "color": "#000000"})";
  teams += "]";
  const std::string p1 = write("teams.json", R"({"format": "throng-snapshot", "version": 1,
      "tick": 1, "mode": "", "agents": [], "plan": {"name": "p", "bounds": {"min": [0, 0],
      "max": [1, 1]}, "walls": [], "zones": [], "teams": )" +
                                                 teams + "}}");
  EXPECT_NE(error_of(p1).find("plan.teams: 256 elements, over the limit 255"), std::string::npos)
      << error_of(p1);
  std::string walls = "[";
  for (std::size_t i = 0; i <= kSnapshotMaxWalls; ++i) walls += i ? ",[0,0,1,1]" : "[0,0,1,1]";
  walls += "]";
  const std::string p2 = write("walls.json", R"({"format": "throng-snapshot", "version": 1,
      "tick": 1, "mode": "", "agents": [], "plan": {"name": "p", "bounds": {"min": [0, 0],
      "max": [1, 1]}, "walls": )" + walls + R"(, "zones": [], "teams": []}})");
  EXPECT_NE(error_of(p2).find("plan.walls: 100001 elements, over the limit"), std::string::npos)
      << error_of(p2);
  const std::string p3 = path("huge.json");
  std::ofstream(p3) << "{";
  fs::resize_file(p3, kSnapshotMaxBytes + 1);
  EXPECT_NE(error_of(p3).find("over the limit"), std::string::npos) << error_of(p3);
  // A name longer than the limit.
  const std::string p4 =
      write("name.json", R"({"format": "throng-snapshot", "version": 1, "tick": 1, "mode": ")" +
                             std::string(kSnapshotMaxName + 1, 'm') + R"("})");
  EXPECT_NE(error_of(p4).find("mode: longer than"), std::string::npos) << error_of(p4);
}

TEST_F(SnapshotFileTest, WriteFailureNamesThePath) {
  const std::string p = path("no/such/dir/s.json");
  try {
    write_snapshot_file(p, sample(1));
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace throng::render
