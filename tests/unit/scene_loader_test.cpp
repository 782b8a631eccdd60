// throng::scene: the shipped scenes load and mean what they claim (checked with geometry
// written here, independently of the loader), valid input converts field by field, and every
// kind of broken input is refused with the right code, file name and JSON path.

#include "throng/scene/scene_loader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <queue>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using throng::scene::load_scene_file;
using throng::scene::parse_scene;
using throng::sim::Area;
using throng::sim::ErrorCode;
using throng::sim::PlanEnd;
using throng::sim::PlanOrder;
using throng::sim::Rect;
using throng::sim::SceneDesc;
using throng::sim::Vec2;
using throng::sim::WallSegment;

std::string scene_path(const std::string& file) {
  return std::string(THRONG_SOURCE_DIR) + "/content/scenes/" + file;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// ---- Geometry, written independently of the loader --------------------------------------------

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const double abx = b.x - a.x, aby = b.y - a.y;
  const double apx = p.x - a.x, apy = p.y - a.y;
  const double len2 = abx * abx + aby * aby;
  double t = len2 > 0 ? (apx * abx + apy * aby) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(apx - t * abx, apy - t * aby);
}

double orient(Vec2 a, Vec2 b, Vec2 c) {
  return (double{b.x} - a.x) * (double{c.y} - a.y) - (double{b.y} - a.y) * (double{c.x} - a.x);
}

bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = orient(c, d, a), d2 = orient(c, d, b);
  const double d3 = orient(a, b, c), d4 = orient(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  // Touching or collinear cases.
  return point_segment_distance(a, c, d) < 1e-9 || point_segment_distance(b, c, d) < 1e-9 ||
         point_segment_distance(c, a, b) < 1e-9 || point_segment_distance(d, a, b) < 1e-9;
}

double point_rect_distance(Vec2 p, const Rect& r) {
  const double dx = std::max({double{r.min.x} - p.x, 0.0, double{p.x} - r.max.x});
  const double dy = std::max({double{r.min.y} - p.y, 0.0, double{p.y} - r.max.y});
  return std::hypot(dx, dy);
}

// Distance between a wall segment and an area (0 when they touch or overlap).
double wall_area_distance(const WallSegment& w, const Area& area) {
  if (area.is_circle()) {
    return std::max(0.0, point_segment_distance(area.center, w.a, w.b) - area.radius);
  }
  const Rect& r = area.rect;
  if (r.contains(w.a) || r.contains(w.b)) return 0.0;
  const Vec2 corners[4] = {r.min, {r.max.x, r.min.y}, r.max, {r.min.x, r.max.y}};
  double d = std::min(point_rect_distance(w.a, r), point_rect_distance(w.b, r));
  for (int i = 0; i < 4; ++i) {
    if (segments_intersect(w.a, w.b, corners[i], corners[(i + 1) % 4])) return 0.0;
    d = std::min(d, point_segment_distance(corners[i], w.a, w.b));
  }
  return d;
}

Vec2 area_centre(const Area& a) {
  if (a.is_circle()) return a.center;
  return {(a.rect.min.x + a.rect.max.x) / 2, (a.rect.min.y + a.rect.max.y) / 2};
}

bool crosses_any_wall(const SceneDesc& s, Vec2 a, Vec2 b) {
  return std::any_of(s.walls.begin(), s.walls.end(),
                     [&](const WallSegment& w) { return segments_intersect(a, b, w.a, w.b); });
}

// Where a disc of `radius` can go: a grid of 0.1 m cells over the bounds, free where the cell
// centre is at least `radius` from every wall, flooded from the free cells of a spawn area.
class Reach {
public:
  Reach(const SceneDesc& s, double radius) : s_(s) {
    nx_ = static_cast<int>(std::ceil(s.bounds.width() / kCell));
    ny_ = static_cast<int>(std::ceil(s.bounds.height() / kCell));
    free_.assign(static_cast<size_t>(nx_ * ny_), 0);
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        const Vec2 c = centre(x, y);
        bool ok = true;
        for (const WallSegment& w : s.walls) {
          if (point_segment_distance(c, w.a, w.b) < radius) {
            ok = false;
            break;
          }
        }
        free_[idx(x, y)] = ok ? 1 : 0;
      }
    }
  }

  // Cells reachable from the free cells inside `from`.
  std::vector<char> flood(const Area& from) const {
    std::vector<char> seen(free_.size(), 0);
    std::queue<std::pair<int, int>> q;
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        if (free_[idx(x, y)] && from.contains(centre(x, y))) {
          seen[idx(x, y)] = 1;
          q.emplace(x, y);
        }
      }
    }
    const int dx[4] = {1, -1, 0, 0};
    const int dy[4] = {0, 0, 1, -1};
    while (!q.empty()) {
      const auto [x, y] = q.front();
      q.pop();
      for (int k = 0; k < 4; ++k) {
        const int ax = x + dx[k], ay = y + dy[k];
        if (ax < 0 || ay < 0 || ax >= nx_ || ay >= ny_) continue;
        if (!free_[idx(ax, ay)] || seen[idx(ax, ay)]) continue;
        seen[idx(ax, ay)] = 1;
        q.emplace(ax, ay);
      }
    }
    return seen;
  }

  bool reaches(const std::vector<char>& seen, const Area& to) const {
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        if (seen[idx(x, y)] && to.contains(centre(x, y))) return true;
      }
    }
    return false;
  }

  bool reaches(const std::vector<char>& seen, Vec2 p) const {
    const int x = static_cast<int>((p.x - s_.bounds.min.x) / kCell);
    const int y = static_cast<int>((p.y - s_.bounds.min.y) / kCell);
    return seen[idx(x, y)] != 0;
  }

  static size_t count(const std::vector<char>& seen) {
    return static_cast<size_t>(std::count(seen.begin(), seen.end(), 1));
  }

private:
  static constexpr double kCell = 0.1;
  [[nodiscard]] size_t idx(int x, int y) const { return static_cast<size_t>(y * nx_ + x); }
  [[nodiscard]] Vec2 centre(int x, int y) const {
    return {static_cast<float>(s_.bounds.min.x + (x + 0.5) * kCell),
            static_cast<float>(s_.bounds.min.y + (y + 0.5) * kCell)};
  }
  const SceneDesc& s_;
  int nx_ = 0;
  int ny_ = 0;
  std::vector<char> free_;
};

uint64_t total_initial(const SceneDesc& s) {
  uint64_t n = 0;
  for (const auto& sp : s.spawners) n += sp.initial;
  return n;
}

// Merged x-intervals (or y-intervals) of the walls lying on the line y = c (or x = c).
std::vector<std::pair<float, float>> walls_on_line(const SceneDesc& s, bool horizontal, float c) {
  std::vector<std::pair<float, float>> iv;
  for (const WallSegment& w : s.walls) {
    const float a0 = horizontal ? w.a.y : w.a.x, a1 = horizontal ? w.b.y : w.b.x;
    if (std::fabs(a0 - c) > 1e-4f || std::fabs(a1 - c) > 1e-4f) continue;
    const float u0 = horizontal ? w.a.x : w.a.y, u1 = horizontal ? w.b.x : w.b.y;
    iv.emplace_back(std::min(u0, u1), std::max(u0, u1));
  }
  std::sort(iv.begin(), iv.end());
  std::vector<std::pair<float, float>> merged;
  for (const auto& i : iv) {
    if (!merged.empty() && i.first <= merged.back().second + 1e-4f) {
      merged.back().second = std::max(merged.back().second, i.second);
    } else {
      merged.push_back(i);
    }
  }
  return merged;
}

// ---- Every shipped scene ----------------------------------------------------------------------

class ShippedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScene, LoadsAndIsConsistent) {
  const std::string file = GetParam();
  auto r = load_scene_file(scene_path(file));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;

  EXPECT_EQ(s.name + ".json", file);
  EXPECT_GT(s.bounds.width(), 0.0f);
  EXPECT_GT(s.bounds.height(), 0.0f);
  ASSERT_FALSE(s.goals.empty());
  ASSERT_FALSE(s.plans.empty());
  ASSERT_FALSE(s.spawners.empty());

  for (const WallSegment& w : s.walls) {
    EXPECT_TRUE(is_finite(w.a) && is_finite(w.b));
    EXPECT_GT(length(w.b - w.a), 0.0f);
    EXPECT_TRUE(s.bounds.contains(w.a) && s.bounds.contains(w.b));
  }
  for (const auto& g : s.goals) {
    const Rect b = g.area.bounds();
    EXPECT_TRUE(s.bounds.contains(b.min) && s.bounds.contains(b.max)) << g.name;
    EXPECT_GT(b.area(), 0.0f) << g.name;
  }
  for (const auto& p : s.plans) {
    ASSERT_FALSE(p.goals.empty()) << p.name;
    for (const uint32_t g : p.goals) EXPECT_LT(g, s.goals.size()) << p.name;
    EXPECT_LE(p.dwell_min, p.dwell_max) << p.name;
  }

  const float clearance = std::max(s.crowd.radius_max, s.crowd.tracked_radius);
  const Reach reach(s, s.crowd.radius_max);
  bool emits = false;
  for (const auto& sp : s.spawners) {
    SCOPED_TRACE("spawner " + sp.name);
    ASSERT_LT(sp.plan, s.plans.size());
    ASSERT_EQ(sp.groups.sizes.size(), sp.groups.weights.size());
    ASSERT_FALSE(sp.groups.sizes.empty());
    for (const uint32_t g : sp.groups.sizes) {
      EXPECT_GE(g, 1u);
      EXPECT_LE(g, 16u);
    }
    const Rect b = sp.area.bounds();
    EXPECT_TRUE(s.bounds.contains(b.min) && s.bounds.contains(b.max));
    // Nobody starts inside or touching a wall: areas keep a body radius from every wall.
    for (size_t w = 0; w < s.walls.size(); ++w) {
      EXPECT_GE(wall_area_distance(s.walls[w], sp.area), clearance) << "wall " << w;
    }
    // Every goal of its plan can be walked to by the widest person.
    const auto seen = reach.flood(sp.area);
    EXPECT_GT(Reach::count(seen), 0u);
    for (const uint32_t g : s.plans[sp.plan].goals) {
      EXPECT_TRUE(reach.reaches(seen, s.goals[g].area)) << "goal " << s.goals[g].name;
    }
    emits = emits || sp.initial > 0 || sp.rate > 0.0f;
  }
  EXPECT_TRUE(emits);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedScene,
                         ::testing::Values("plaza.json", "corridor.json", "hall.json"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           std::string n = p.param;
                           return n.substr(0, n.find('.'));
                         });

TEST(ShippedScenes, PlazaIsTheSeedSetup) {
  auto r = load_scene_file(scene_path("plaza.json"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;

  EXPECT_EQ(total_initial(s), 2000u);
  EXPECT_FLOAT_EQ(s.bounds.width(), 40.0f);
  EXPECT_FLOAT_EQ(s.bounds.height(), 30.0f);
  for (const auto& sp : s.spawners) {
    EXPECT_EQ(sp.groups.sizes, (std::vector<uint32_t>{1, 2, 3})) << sp.name;
    EXPECT_EQ(sp.groups.weights, (std::vector<float>{0.5f, 0.3f, 0.2f})) << sp.name;
    EXPECT_EQ(s.plans[sp.plan].name, "wander");
  }
  // The scene's one plan, then one sink plan per evacuation exit (made by the loader).
  ASSERT_EQ(s.plans.size(), 1u + s.game.evacuation.exits.size());
  const auto& wander = s.plans[0];
  EXPECT_EQ(wander.order, PlanOrder::Random);
  EXPECT_EQ(wander.end, PlanEnd::Loop);
  EXPECT_FALSE(wander.respawn);
  EXPECT_FLOAT_EQ(wander.dwell_min, 0.0f);
  EXPECT_FLOAT_EQ(wander.dwell_max, 4.0f);
  EXPECT_EQ(wander.goals.size(), s.goals.size());  // wanders between all goals

  // Goals near the edges (within 3.5 m of the boundary) and inside.
  int edge = 0, inner = 0;
  for (const auto& g : s.goals) {
    const Rect b = g.area.bounds();
    const bool near_edge = b.min.x - s.bounds.min.x < 3.5f || s.bounds.max.x - b.max.x < 3.5f ||
                           b.min.y - s.bounds.min.y < 3.5f || s.bounds.max.y - b.max.y < 3.5f;
    (near_edge ? edge : inner)++;
  }
  EXPECT_GE(edge, 4);
  EXPECT_LE(edge, 6);
  EXPECT_GE(inner, 2);

  // Enclosed: walls cover each side of the bounds completely.
  for (const auto& [horizontal, c, lo, hi] :
       {std::tuple{true, s.bounds.min.y, s.bounds.min.x, s.bounds.max.x},
        std::tuple{true, s.bounds.max.y, s.bounds.min.x, s.bounds.max.x},
        std::tuple{false, s.bounds.min.x, s.bounds.min.y, s.bounds.max.y},
        std::tuple{false, s.bounds.max.x, s.bounds.min.y, s.bounds.max.y}}) {
    const auto iv = walls_on_line(s, horizontal, c);
    ASSERT_EQ(iv.size(), 1u) << "side " << (horizontal ? "y=" : "x=") << c << " has gaps";
    EXPECT_LE(iv[0].first, lo);
    EXPECT_GE(iv[0].second, hi);
  }

  // Something stands in the middle (the fountain): nobody can reach the centre point.
  const Reach reach(s, s.crowd.radius_max);
  const Vec2 mid{(s.bounds.min.x + s.bounds.max.x) / 2, (s.bounds.min.y + s.bounds.max.y) / 2};
  for (const auto& sp : s.spawners) {
    EXPECT_FALSE(reach.reaches(reach.flood(sp.area), mid)) << sp.name;
  }
  EXPECT_GE(s.walls.size(), 4u + 8u + 2u * 4u);  // boundary, fountain, at least two rects

  // The show: the synthetic camera with 12 people (and the lights off and on once), the
  // installation mode, and what the other modes need (pens, exits).
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_NE(s.cameras[0].source.find("synthetic:people=12"), std::string::npos);
  EXPECT_NE(s.cameras[0].source.find("lights=off@"), std::string::npos);
  EXPECT_EQ(s.cameras[0].name, "floor");  // what the docs' relearn-background example names
  EXPECT_EQ(s.game.mode, throng::sim::GameMode::Installation);
  EXPECT_GE(s.game.herding.zones.size(), 2u);
  EXPECT_EQ(s.game.evacuation.exits.size(), 4u);
}

TEST(ShippedScenes, CorridorIsBidirectional) {
  auto r = load_scene_file(scene_path("corridor.json"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;

  // Two walls along the long sides, 20 m long and 4 m apart (other walls may close the ends).
  std::vector<WallSegment> sides;
  for (const WallSegment& w : s.walls) {
    if (w.a.y == w.b.y) sides.push_back(w);
  }
  ASSERT_EQ(sides.size(), 2u);
  for (const WallSegment& w : sides) EXPECT_FLOAT_EQ(std::fabs(w.b.x - w.a.x), 20.0f);
  EXPECT_FLOAT_EQ(std::fabs(sides[0].a.y - sides[1].a.y), 4.0f);
  const float x0 = std::min(sides[0].a.x, sides[0].b.x);
  const float x1 = std::max(sides[0].a.x, sides[0].b.x);
  for (const WallSegment& w : s.walls) {  // nothing inside the corridor but its side walls
    EXPECT_TRUE(w.a.y == w.b.y || (w.a.x == w.b.x && (w.a.x <= x0 || w.a.x >= x1)));
  }
  EXPECT_LT(s.bounds.min.x, x0);  // the bounds go past the corridor
  EXPECT_GT(s.bounds.max.x, x1);

  EXPECT_EQ(total_initial(s), 0u);
  ASSERT_EQ(s.spawners.size(), 2u);
  float direction_sum = 0.0f;
  for (const auto& sp : s.spawners) {
    SCOPED_TRACE(sp.name);
    EXPECT_EQ(sp.initial, 0u);
    EXPECT_FLOAT_EQ(sp.rate, 1.5f);
    EXPECT_EQ(sp.total, 100u);
    EXPECT_EQ(sp.groups.sizes, std::vector<uint32_t>{1});
    const auto& plan = s.plans[sp.plan];
    EXPECT_EQ(plan.end, PlanEnd::Sink);
    EXPECT_FALSE(plan.respawn);
    ASSERT_EQ(plan.goals.size(), 1u);
    // The plan's goal is at the other end of the corridor.
    const float from = area_centre(sp.area).x;
    const float to = area_centre(s.goals[plan.goals[0]].area).x;
    EXPECT_GE(std::fabs(to - from), 16.0f);
    const Rect g = s.goals[plan.goals[0]].area.bounds();
    EXPECT_TRUE(g.max.x <= x0 + 1.0f || g.min.x >= x1 - 1.0f);
    direction_sum += to > from ? 1.0f : -1.0f;
  }
  EXPECT_FLOAT_EQ(direction_sum, 0.0f);  // one stream each way
}

TEST(ShippedScenes, HallHasRoomsAndDoors) {
  auto r = load_scene_file(scene_path("hall.json"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;

  EXPECT_EQ(total_initial(s), 400u);
  EXPECT_FLOAT_EQ(s.bounds.width(), 40.0f);
  EXPECT_FLOAT_EQ(s.bounds.height(), 25.0f);
  ASSERT_EQ(s.plans.size(), 1u);
  EXPECT_EQ(s.plans[0].order, PlanOrder::Random);
  EXPECT_EQ(s.plans[0].end, PlanEnd::Loop);
  EXPECT_GT(s.plans[0].dwell_max, 0.0f);
  for (const auto& sp : s.spawners) {
    EXPECT_EQ(sp.groups.sizes, (std::vector<uint32_t>{1, 2, 3})) << sp.name;
  }

  // Goals in different rooms: a straight line between any two room goals meets a wall.
  std::vector<const throng::sim::GoalDesc*> rooms;
  for (const auto& g : s.goals) {
    if (starts_with(g.name, "room")) rooms.push_back(&g);
  }
  ASSERT_GE(rooms.size(), 3u);
  for (size_t i = 0; i < rooms.size(); ++i) {
    for (size_t j = i + 1; j < rooms.size(); ++j) {
      EXPECT_TRUE(crosses_any_wall(s, area_centre(rooms[i]->area), area_centre(rooms[j]->area)))
          << rooms[i]->name << " and " << rooms[j]->name << " are not separated";
    }
  }

  // The wall between the hall and the north rooms has doors 1.2-2.5 m wide.
  const auto iv = walls_on_line(s, true, 17.0f);
  ASSERT_GE(iv.size(), 2u);
  for (size_t i = 0; i + 1 < iv.size(); ++i) {
    const float door = iv[i + 1].first - iv[i].second;
    EXPECT_GE(door, 1.2f);
    EXPECT_LE(door, 2.5f);
  }
}

// ---- Valid input converts field by field ------------------------------------------------------

constexpr const char* kBounds = R"("bounds": {"min": [0, 0], "max": [10, 10]})";

throng::sim::Result<SceneDesc> parse_with_bounds(const std::string& rest) {
  return parse_scene("{" + std::string(kBounds) + (rest.empty() ? "" : ", " + rest) + "}",
                     "test.json");
}

TEST(SceneLoader, MinimalSceneGetsTheStructDefaults) {
  auto r = parse_with_bounds("");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc def;
  EXPECT_EQ(r->name, "");
  EXPECT_FLOAT_EQ(r->bounds.max.x, 10.0f);
  EXPECT_TRUE(r->walls.empty() && r->goals.empty() && r->plans.empty() && r->spawners.empty());
  EXPECT_EQ(r->sim.dt, def.sim.dt);
  EXPECT_EQ(r->sim.seed, def.sim.seed);
  EXPECT_EQ(r->sim.reorder_interval, def.sim.reorder_interval);
  EXPECT_EQ(r->sim.force.A, def.sim.force.A);
  EXPECT_EQ(r->crowd.speed_mean, def.crowd.speed_mean);
  EXPECT_EQ(r->field_resolution, def.field_resolution);
}

TEST(SceneLoader, ConvertsEveryWallForm) {
  auto r = parse_with_bounds(R"("walls": [
      {"segment": [[1, 1], [2, 1]]},
      {"name": "open", "polyline": [[1, 2], [2, 2], [2, 3]]},
      {"polyline": [[5, 5], [6, 5], [6, 6]], "closed": true},
      {"rect": {"min": [7, 7], "max": [8, 9]}}])");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& w = r->walls;
  ASSERT_EQ(w.size(), 1u + 2u + 3u + 4u);
  auto eq = [](const WallSegment& s, Vec2 a, Vec2 b) {
    return s.a.x == a.x && s.a.y == a.y && s.b.x == b.x && s.b.y == b.y;
  };
  EXPECT_TRUE(eq(w[0], {1, 1}, {2, 1}));
  EXPECT_TRUE(eq(w[1], {1, 2}, {2, 2}));
  EXPECT_TRUE(eq(w[2], {2, 2}, {2, 3}));
  EXPECT_TRUE(eq(w[3], {5, 5}, {6, 5}));
  EXPECT_TRUE(eq(w[4], {6, 5}, {6, 6}));
  EXPECT_TRUE(eq(w[5], {6, 6}, {5, 5}));  // closing segment
  // The rect is a closed box: each corner is the end of one side and the start of the next.
  for (size_t i = 6; i < 10; ++i) {
    const size_t next = i == 9 ? 6 : i + 1;
    EXPECT_TRUE(eq(w[i], w[i].a, w[next].a));
    EXPECT_TRUE(w[i].a.x == 7 || w[i].a.x == 8);
    EXPECT_TRUE(w[i].a.y == 7 || w[i].a.y == 9);
  }
  EXPECT_FALSE(w[6].a.x == w[7].a.x && w[6].a.y == w[7].a.y);
}

TEST(SceneLoader, ResolvesNamesToIndices) {
  auto r = parse_with_bounds(R"(
    "goals": [{"name": "a", "rect": {"min": [1, 1], "max": [2, 2]}},
              {"name": "b", "circle": {"center": [5, 5], "radius": 0.5},
               "field_bounds": {"min": [3, 3], "max": [8, 8]}}],
    "plans": [{"name": "there", "goals": ["b"]},
              {"name": "tour", "goals": ["b", "a", "b"], "order": "random", "end": "sink",
               "respawn": true, "dwell": [0.5, 2]}],
    "spawners": [{"name": "s", "area": {"circle": {"center": [8, 2], "radius": 1}},
                  "plan": "tour", "initial": 7, "rate": 0.25, "total": 9,
                  "groups": {"sizes": [2, 4], "weights": [3, 1]}},
                 {"area": {"rect": {"min": [1, 8], "max": [2, 9]}}}])");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;
  ASSERT_EQ(s.goals.size(), 2u);
  EXPECT_FALSE(s.goals[0].area.is_circle());
  EXPECT_FLOAT_EQ(s.goals[0].area.rect.max.y, 2.0f);
  EXPECT_FALSE(s.goals[0].field_bounds.has_value());
  EXPECT_TRUE(s.goals[1].area.is_circle());
  EXPECT_FLOAT_EQ(s.goals[1].area.radius, 0.5f);
  ASSERT_TRUE(s.goals[1].field_bounds.has_value());
  EXPECT_FLOAT_EQ(s.goals[1].field_bounds->min.x, 3.0f);

  ASSERT_EQ(s.plans.size(), 2u);
  EXPECT_EQ(s.plans[0].goals, std::vector<uint32_t>{1});
  EXPECT_EQ(s.plans[0].order, PlanOrder::Sequence);  // defaults
  EXPECT_EQ(s.plans[0].end, PlanEnd::Loop);
  EXPECT_EQ(s.plans[1].goals, (std::vector<uint32_t>{1, 0, 1}));
  EXPECT_EQ(s.plans[1].order, PlanOrder::Random);
  EXPECT_EQ(s.plans[1].end, PlanEnd::Sink);
  EXPECT_TRUE(s.plans[1].respawn);
  EXPECT_FLOAT_EQ(s.plans[1].dwell_min, 0.5f);
  EXPECT_FLOAT_EQ(s.plans[1].dwell_max, 2.0f);

  ASSERT_EQ(s.spawners.size(), 2u);
  EXPECT_EQ(s.spawners[0].name, "s");
  EXPECT_EQ(s.spawners[0].plan, 1u);
  EXPECT_EQ(s.spawners[0].initial, 7u);
  EXPECT_FLOAT_EQ(s.spawners[0].rate, 0.25f);
  EXPECT_EQ(s.spawners[0].total, 9u);
  EXPECT_EQ(s.spawners[0].groups.sizes, (std::vector<uint32_t>{2, 4}));
  EXPECT_EQ(s.spawners[0].groups.weights, (std::vector<float>{3, 1}));
  // Omitted: the first plan, no agents, one agent per group.
  EXPECT_EQ(s.spawners[1].plan, 0u);
  EXPECT_EQ(s.spawners[1].initial, 0u);
  EXPECT_EQ(s.spawners[1].groups.sizes, std::vector<uint32_t>{1});
}

TEST(SceneLoader, GroupWeightsDefaultToUniform) {
  auto r = parse_with_bounds(R"(
    "goals": [{"name": "a", "rect": {"min": [1, 1], "max": [2, 2]}}],
    "plans": [{"name": "p", "goals": ["a"]}],
    "spawners": [{"area": {"rect": {"min": [4, 4], "max": [6, 6]}},
                  "groups": {"sizes": [1, 2, 5]}}])");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->spawners[0].groups.sizes, (std::vector<uint32_t>{1, 2, 5}));
  EXPECT_EQ(r->spawners[0].groups.weights, (std::vector<float>{1, 1, 1}));
}

TEST(SceneLoader, ReadsCrowdForcesAndSim) {
  // Every ForceParams member by its C++ name, each with a value unlike its default.
  auto r = parse_with_bounds(R"(
    "name": "tuned", "description": "free text",
    "crowd": {"speed_mean": 1.1, "speed_sd": 0.1, "speed_min": 0.6, "speed_max": 1.9,
              "radius_min": 0.2, "radius_max": 0.3, "tracked_radius": 0.35},
    "forces": {"tau": 0.4, "speed_cap_factor": 1.2, "A": 1500, "B": 0.09, "k": 100000,
               "kappa": 200000, "mass": 70, "anisotropy": 0.3, "cutoff": 2.5,
               "sliding_fix": false, "fix_epsilon": 0.2, "fix_upsilon": 0.25, "beta1": 3.5,
               "beta2": 2.5, "beta3": 1.5, "group_d0": 0.7, "vision_half_angle": 1.2,
               "follow_distance": 1.0, "follow_lookahead": 0.7, "max_acceleration": 250},
    "sim": {"dt": 0.02, "seed": 9223372036854775809, "reorder_interval": 4},
    "field_resolution": 0.25)");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const SceneDesc& s = *r;
  EXPECT_EQ(s.name, "tuned");
  EXPECT_FLOAT_EQ(s.crowd.speed_mean, 1.1f);
  EXPECT_FLOAT_EQ(s.crowd.speed_sd, 0.1f);
  EXPECT_FLOAT_EQ(s.crowd.speed_min, 0.6f);
  EXPECT_FLOAT_EQ(s.crowd.speed_max, 1.9f);
  EXPECT_FLOAT_EQ(s.crowd.radius_min, 0.2f);
  EXPECT_FLOAT_EQ(s.crowd.radius_max, 0.3f);
  EXPECT_FLOAT_EQ(s.crowd.tracked_radius, 0.35f);
  const auto& f = s.sim.force;
  EXPECT_FLOAT_EQ(f.tau, 0.4f);
  EXPECT_FLOAT_EQ(f.speed_cap_factor, 1.2f);
  EXPECT_FLOAT_EQ(f.A, 1500.0f);
  EXPECT_FLOAT_EQ(f.B, 0.09f);
  EXPECT_FLOAT_EQ(f.k, 100000.0f);
  EXPECT_FLOAT_EQ(f.kappa, 200000.0f);
  EXPECT_FLOAT_EQ(f.mass, 70.0f);
  EXPECT_FLOAT_EQ(f.anisotropy, 0.3f);
  EXPECT_FLOAT_EQ(f.cutoff, 2.5f);
  EXPECT_FALSE(f.sliding_fix);
  EXPECT_FLOAT_EQ(f.fix_epsilon, 0.2f);
  EXPECT_FLOAT_EQ(f.fix_upsilon, 0.25f);
  EXPECT_FLOAT_EQ(f.beta1, 3.5f);
  EXPECT_FLOAT_EQ(f.beta2, 2.5f);
  EXPECT_FLOAT_EQ(f.beta3, 1.5f);
  EXPECT_FLOAT_EQ(f.group_d0, 0.7f);
  EXPECT_FLOAT_EQ(f.vision_half_angle, 1.2f);
  EXPECT_FLOAT_EQ(f.follow_distance, 1.0f);
  EXPECT_FLOAT_EQ(f.follow_lookahead, 0.7f);
  EXPECT_FLOAT_EQ(f.max_acceleration, 250.0f);
  EXPECT_DOUBLE_EQ(s.sim.dt, 0.02);
  EXPECT_EQ(s.sim.seed, uint64_t{9223372036854775809u});
  EXPECT_EQ(s.sim.reorder_interval, 4u);
  EXPECT_FLOAT_EQ(s.field_resolution, 0.25f);
}

// ---- Broken input -----------------------------------------------------------------------------

struct Broken {
  const char* name;  // test name; the source name is "broken/<name>.json"
  std::string json;  // the scene text
  std::string path;  // JSON pointer the message must name
  const char* what;  // and a fragment of its explanation
  ErrorCode code = ErrorCode::InvalidScene;
};

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

std::string B(const std::string& rest) {
  return "{" + std::string(kBounds) + ", " + rest + "}";
}

// A goal "g" and a plan "p" visiting it, for spawner cases.
const std::string kGP = R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [2, 2]}}],
                           "plans": [{"name": "p", "goals": ["g"]}])";
std::string S(const std::string& spawner) {
  return B(kGP + R"(, "spawners": [)" + spawner + "]");
}
const std::string kArea = R"("area": {"rect": {"min": [4, 4], "max": [6, 6]}})";

std::vector<Broken> broken_cases() {
  return {
      // Syntax
      {"trailing_comma", "{\n  " + std::string(kBounds) + ",\n}", "/bounds", "line 3, column 1"},
      {"empty_text", "", "/", "line 1, column 1 (byte offset 0)"},
      {"nan_literal", R"({"bounds": {"min": [NaN, 0], "max": [10, 10]}})", "/bounds/min/0",
       "syntax error"},
      {"number_overflow", B(R"("field_resolution": 1e400)"), "/field_resolution", "overflow"},
      {"duplicate_key", B(R"("crowd": {"speed_mean": 1.2, "speed_mean": 1.4})"),
       "/crowd/speed_mean", "duplicate key"},
      {"too_deep", std::string(40, '[') + std::string(40, ']'), repeat("/0", 32),
       "nesting is deeper than 32 levels"},
      // Structure and keys
      {"root_not_object", "[]", "/", "expected an object"},
      {"missing_bounds", R"({"name": "x"})", "/bounds", "required key is missing"},
      {"unknown_root_key", B(R"("wals": [])"), "/wals", R"(did you mean "walls")"},
      {"unknown_key_escaped", B(R"("a/b~c": 1)"), "/a~1b~0c", "unknown key"},
      {"unknown_force_key", B(R"("forces": {"tua": 0.5})"), "/forces/tua", R"(did you mean "tau")"},
      {"unknown_circle_key",
       B(R"("goals": [{"name": "g", "circle": {"center": [5, 5], "raduis": 1}}])"),
       "/goals/0/circle/raduis", R"(did you mean "radius")"},
      {"unrelated_key_lists_choices", B(R"("sim": {"zzzzzz": 1})"), "/sim/zzzzzz",
       R"(expected one of "dt", "seed", "reorder_interval")"},
      {"name_not_string", B(R"("name": 3)"), "/name", "expected a string, got 3"},
      {"description_not_string", B(R"("description": ["a"])"), "/description", "expected a string"},
      // Points and rects
      {"rect_min_three_numbers", S(R"({"area": {"rect": {"min": [4, 4, 4], "max": [6, 6]}}})"),
       "/spawners/0/area/rect/min", "expected an array of 2 numbers"},
      {"point_with_string", R"({"bounds": {"min": [0, 0], "max": [10, "10"]}})", "/bounds/max",
       "expected an array of 2 numbers"},
      {"bounds_min_above_max", R"({"bounds": {"min": [10, 0], "max": [0, 10]}})", "/bounds",
       "must be less than max"},
      {"bounds_not_object", R"({"bounds": [0, 0, 10, 10]})", "/bounds", "expected an object"},
      {"goal_rect_zero_width",
       B(R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [1, 2]}}])"), "/goals/0/rect",
       "must be less than max"},
      {"coordinate_overflows_float", R"({"bounds": {"min": [0, 0], "max": [1e39, 10]}})",
       "/bounds/max/0", "32-bit float"},
      // Goals
      {"circle_negative_radius",
       B(R"("goals": [{"name": "g", "circle": {"center": [5, 5], "radius": -1}}])"),
       "/goals/0/circle/radius", "must be > 0, got -1"},
      {"goal_outside_bounds",
       B(R"("goals": [{"name": "g", "circle": {"center": [9.5, 5], "radius": 1}}])"),
       "/goals/0/circle", "outside the scene bounds"},
      {"goal_without_area", B(R"("goals": [{"name": "g"}])"), "/goals/0",
       R"(needs a "rect" or a "circle")"},
      {"goal_rect_and_circle", B(R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [2, 2]},
                       "circle": {"center": [5, 5], "radius": 1}}])"),
       "/goals/0", "has both"},
      {"goal_empty_name", B(R"("goals": [{"name": "", "rect": {"min": [1, 1], "max": [2, 2]}}])"),
       "/goals/0/name", "must not be empty"},
      {"goal_duplicate_name", B(R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [2, 2]}},
                      {"name": "g", "rect": {"min": [3, 3], "max": [4, 4]}}])"),
       "/goals/1/name", R"(duplicate goal name "g" (also /goals/0))"},
      {"field_bounds_miss_goal",
       B(R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [2, 2]},
                       "field_bounds": {"min": [5, 5], "max": [10, 10]}}])"),
       "/goals/0/field_bounds", "must contain the goal's area"},
      {"goals_not_array", B(R"("goals": {"name": "g"})"), "/goals", "expected an array of goals"},
      // Plans
      {"plan_unknown_goal",
       B(R"("goals": [{"name": "north", "rect": {"min": [1, 1], "max": [2, 2]}}],
            "plans": [{"name": "p", "goals": ["north", "nrth"]}])"),
       "/plans/0/goals/1", R"(unknown goal "nrth" (did you mean "north"?))"},
      {"plan_goal_without_goals", B(R"("plans": [{"name": "p", "goals": ["g"]}])"),
       "/plans/0/goals/0", "the scene has no goals"},
      {"plan_empty_goals", B(R"("plans": [{"name": "p", "goals": []}])"), "/plans/0/goals",
       "at least one goal"},
      {"plan_goals_not_array",
       B(kGP.substr(0, kGP.find("\"plans\"")) + R"("plans": [{"name": "p", "goals": "g"}])"),
       "/plans/0/goals", "expected an array of goal names"},
      {"plan_missing_name", B(R"("plans": [{"goals": []}])"), "/plans/0/name",
       "required key is missing"},
      {"plan_bad_order",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "order": "randm"}])"),
       "/plans/0/order", R"(expected "sequence" or "random", got the string "randm")"},
      {"plan_bad_end",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "end": "exit"}])"),
       "/plans/0/end", R"(expected "loop", "sink" or "stop")"},
      {"plan_respawn_without_sink",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "respawn": true}])"),
       "/plans/0/respawn", R"("end": "sink")"},
      {"plan_dwell_reversed",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "dwell": [4, 1]}])"),
       "/plans/0/dwell", "min 4 must not exceed max 1"},
      {"plan_dwell_negative",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "dwell": [-1, 2]}])"),
       "/plans/0/dwell/0", "must be >= 0"},
      {"plan_dwell_scalar",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"], "dwell": 3}])"),
       "/plans/0/dwell", "expected an array of 2 numbers [min, max]"},
      {"plan_duplicate_name",
       B(kGP.substr(0, kGP.find("\"plans\"")) +
         R"("plans": [{"name": "p", "goals": ["g"]}, {"name": "p", "goals": ["g"]}])"),
       "/plans/1/name", R"(duplicate plan name "p")"},
      // Spawners
      {"spawner_unknown_plan", S("{" + kArea + R"(, "plan": "q"})"), "/spawners/0/plan",
       R"(unknown plan "q")"},
      {"spawner_without_any_plan",
       B(R"("spawners": [{"area": {"rect": {"min": [4, 4], "max": [6, 6]}}}])"), "/spawners/0/plan",
       "the scene has no plans"},
      {"spawner_without_area", S(R"({"plan": "p"})"), "/spawners/0/area",
       "required key is missing"},
      {"spawner_area_outside_bounds", S(R"({"area": {"rect": {"min": [8, 8], "max": [11, 9]}}})"),
       "/spawners/0/area/rect", "outside the scene bounds"},
      {"spawner_area_crosses_wall",
       B(R"("walls": [{"segment": [[0, 1], [10, 1]]}, {"rect": {"min": [5, 5], "max": [7, 7]}}],
            )" +
         kGP + R"(, "spawners": [{"area": {"circle": {"center": [4, 6], "radius": 1.5}}}])"),
       "/spawners/0/area/circle", "overlaps the wall /walls/1"},
      {"spawner_area_inside_walls_box",
       B(R"("walls": [{"rect": {"min": [3, 3], "max": [7, 7]}}], )" + kGP +
         R"(, "spawners": [{"area": {"rect": {"min": [2, 2], "max": [8, 8]}}}])"),
       "/spawners/0/area/rect", "overlaps the wall /walls/0"},
      {"spawner_area_key_misspelt", S(R"({"area": {"rectangle": {}}})"),
       "/spawners/0/area/rectangle", "unknown key"},
      {"spawner_initial_string", S("{" + kArea + R"(, "initial": "ten"})"), "/spawners/0/initial",
       "expected an integer"},
      {"spawner_initial_negative", S("{" + kArea + R"(, "initial": -5})"), "/spawners/0/initial",
       "must be in [0, 4294967295], got -5"},
      {"spawner_initial_fraction", S("{" + kArea + R"(, "initial": 2.5})"), "/spawners/0/initial",
       "expected an integer"},
      {"spawner_initial_too_big", S("{" + kArea + R"(, "initial": 4294967296})"),
       "/spawners/0/initial", "must be in [0, 4294967295]"},
      {"spawner_rate_negative", S("{" + kArea + R"(, "rate": -1.5})"), "/spawners/0/rate",
       "must be >= 0"},
      {"group_size_zero", S("{" + kArea + R"(, "groups": {"sizes": [0, 1]}})"),
       "/spawners/0/groups/sizes/0", "must be in [1, 16], got 0"},
      {"group_size_seventeen", S("{" + kArea + R"(, "groups": {"sizes": [1, 17]}})"),
       "/spawners/0/groups/sizes/1", "must be in [1, 16], got 17"},
      {"group_sizes_empty", S("{" + kArea + R"(, "groups": {"sizes": []}})"),
       "/spawners/0/groups/sizes", "at least one group size"},
      {"group_sizes_missing", S("{" + kArea + R"(, "groups": {"weights": [1]}})"),
       "/spawners/0/groups/sizes", "required key is missing"},
      {"group_weights_mismatch",
       S("{" + kArea + R"(, "groups": {"sizes": [1, 2, 3], "weights": [0.5, 0.5]}})"),
       "/spawners/0/groups/weights", R"(has 2 entries but "sizes" has 3)"},
      {"group_weights_all_zero",
       S("{" + kArea + R"(, "groups": {"sizes": [1, 2], "weights": [0, 0]}})"),
       "/spawners/0/groups/weights", "must not all be zero"},
      {"group_weight_negative",
       S("{" + kArea + R"(, "groups": {"sizes": [1, 2], "weights": [1, -0.5]}})"),
       "/spawners/0/groups/weights/1", "must be >= 0"},
      // Walls
      {"wall_zero_length", B(R"("walls": [{"segment": [[1, 1], [1, 1]]}])"), "/walls/0/segment",
       "zero length"},
      {"wall_segment_three_points", B(R"("walls": [{"segment": [[1, 1], [2, 1], [3, 1]]}])"),
       "/walls/0/segment", "expected an array of 2 points"},
      {"wall_outside_bounds", B(R"("walls": [{"segment": [[1, 1], [11, 1]]}])"),
       "/walls/0/segment/1", "outside the scene bounds"},
      {"wall_point_not_finite_float", B(R"("walls": [{"segment": [[1, 1], [1e300, 1]]}])"),
       "/walls/0/segment/1/0", "32-bit float"},
      {"wall_polyline_repeats_point", B(R"("walls": [{"polyline": [[1, 1], [2, 1], [2, 1]]}])"),
       "/walls/0/polyline/2", "repeats the previous point"},
      {"wall_closed_repeats_first",
       B(R"("walls": [{"polyline": [[1, 1], [2, 1], [2, 2], [1, 1]], "closed": true}])"),
       "/walls/0/polyline/3", "repeats the first point"},
      {"wall_closed_two_points", B(R"("walls": [{"polyline": [[1, 1], [2, 1]], "closed": true}])"),
       "/walls/0/polyline", "at least 3 points"},
      {"wall_closed_on_segment", B(R"("walls": [{"segment": [[1, 1], [2, 1]], "closed": true}])"),
       "/walls/0/closed", R"(only applies to a "polyline")"},
      {"wall_two_kinds",
       B(R"("walls": [{"segment": [[1, 1], [2, 1]], "rect": {"min": [3, 3], "max": [4, 4]}}])"),
       "/walls/0", "exactly one of"},
      {"wall_closed_not_bool",
       B(R"("walls": [{"polyline": [[1, 1], [2, 1], [2, 2]], "closed": "yes"}])"),
       "/walls/0/closed", "expected true or false"},
      {"wall_rect_outside_bounds", B(R"("walls": [{"rect": {"min": [8, 8], "max": [12, 9]}}])"),
       "/walls/0/rect", "outside the scene bounds"},
      // Crowd
      {"crowd_speed_min_above_mean", B(R"("crowd": {"speed_min": 1.5})"), "/crowd/speed_min",
       "speed_min (1.5) must not exceed speed_mean (1.3)"},
      {"crowd_speed_max_below_mean", B(R"("crowd": {"speed_mean": 1.3, "speed_max": 1.0})"),
       "/crowd/speed_max", "speed_mean (1.3) must not exceed speed_max (1)"},
      {"crowd_radius_in_centimetres", B(R"("crowd": {"radius_max": 30})"), "/crowd/radius_max",
       "must be in (0, 1], got 30"},
      {"crowd_radii_reversed", B(R"("crowd": {"radius_min": 0.4, "radius_max": 0.3})"),
       "/crowd/radius_max", "radius_min (0.4) must not exceed radius_max (0.3)"},
      {"crowd_speed_sd_negative", B(R"("crowd": {"speed_sd": -0.1})"), "/crowd/speed_sd",
       "must be in [0, 10]"},
      // Forces
      {"force_anisotropy_above_one", B(R"("forces": {"anisotropy": 1.5})"), "/forces/anisotropy",
       "must be in [0, 1], got 1.5"},
      {"force_tau_zero", B(R"("forces": {"tau": 0})"), "/forces/tau", "must be > 0, got 0"},
      {"force_tau_underflows", B(R"("forces": {"tau": 1e-50})"), "/forces/tau", "must be > 0"},
      {"force_mass_overflows", B(R"("forces": {"mass": 1e39})"), "/forces/mass", "32-bit float"},
      {"force_sliding_fix_number", B(R"("forces": {"sliding_fix": 1})"), "/forces/sliding_fix",
       "expected true or false, got 1"},
      {"force_kappa_null", B(R"("forces": {"kappa": null})"), "/forces/kappa",
       "expected a number, got null"},
      {"force_cutoff_below_contact", B(R"("forces": {"cutoff": 0.5})"), "/forces/cutoff",
       "at least twice the largest body radius"},
      {"force_cutoff_below_tracked_body", B(R"("crowd": {"tracked_radius": 0.9},
                                               "forces": {"cutoff": 1.5})"),
       "/forces/cutoff", "twice the largest body radius (0.9 m)"},
      // Sim
      {"sim_dt_zero", B(R"("sim": {"dt": 0})"), "/sim/dt", "must be in (0, 0.1], got 0"},
      {"sim_dt_negative", B(R"("sim": {"dt": -0.016})"), "/sim/dt", "must be in (0, 0.1]"},
      {"sim_dt_too_large", B(R"("sim": {"dt": 0.5})"), "/sim/dt", "must be in (0, 0.1]"},
      {"sim_dt_string", B(R"("sim": {"dt": "1/60"})"), "/sim/dt", "expected a number"},
      {"sim_seed_negative", B(R"("sim": {"seed": -1})"), "/sim/seed", "must be >= 0"},
      {"sim_reorder_zero", B(R"("sim": {"reorder_interval": 0})"), "/sim/reorder_interval",
       "must be in [1, 4294967295]"},
      // Grid sizes
      {"field_resolution_zero", B(R"("field_resolution": 0)"), "/field_resolution",
       "must be in (0, 5]"},
      {"field_resolution_too_fine",
       B(R"("goals": [{"name": "g", "rect": {"min": [1, 1], "max": [2, 2]}}],
            "field_resolution": 0.001)"),
       "/field_resolution", "100000000 cells"},
      {"bounds_too_large", R"({"bounds": {"min": [0, 0], "max": [100000, 100000]}})", "/bounds",
       "neighbour grid"},
      // Fusion and game sections
      {"game_unknown_mode", B(R"("game": {"mode": "party"})"), "/game/mode", "unknown mode"},
      {"game_evacuation_without_exits", B(R"("game": {"mode": "evacuation"})"), "/game/mode",
       "needs exits"},
      {"game_unknown_exit", B(kGP + R"(, "game": {"evacuation": {"exits": ["gg"]}})"),
       "/game/evacuation/exits/0", R"(did you mean "g")"},
      {"game_exit_twice", B(kGP + R"(, "game": {"evacuation": {"exits": ["g", "g"]}})"),
       "/game/evacuation/exits/1", "listed twice"},
      {"game_team_too_large", B(R"("game": {"teams": {"size": 16}})"), "/game/teams/size",
       "must be in [0, 15]"},
      {"game_unknown_team_plan", B(kGP + R"(, "game": {"teams": {"plan": "q"}})"),
       "/game/teams/plan", "plan"},
      {"game_zone_outside",
       B(R"("game": {"herding": {"zones": [{"name": "z", "rect": {"min": [8, 8], "max": [12, 12]}}]}})"),
       "/game/herding/zones/0/rect", "outside the scene bounds"},
      {"game_unknown_reaction", B(R"("game": {"installation": {"reaction": "flee"}})"),
       "/game/installation/reaction", "unknown reaction"},
      {"fusion_unknown_key", B(R"("fusion": {"ghost_timeut": 3})"), "/fusion/ghost_timeut",
       R"(did you mean "ghost_timeout")"},
      {"fusion_negative_late", B(R"("fusion": {"late": 0})"), "/fusion/late", "must be in (0, 60]"},
      // Camera names
      {"camera_name_with_space", B(R"("cameras": [{"name": "north gate", "source": "a:"}])"),
       "/cameras/0/name",
       R"(must be 1 to 64 characters of A-Z, a-z, 0-9, '.', '_' and '-', got "north gate")"},
      {"camera_name_with_slash", B(R"("cameras": [{"name": "a/b", "source": "a:"}])"),
       "/cameras/0/name", "must be 1 to 64 characters"},
      {"camera_name_empty", B(R"("cameras": [{"name": "", "source": "a:"}])"), "/cameras/0/name",
       "must be 1 to 64 characters"},
      {"camera_name_too_long",
       B(R"("cameras": [{"name": ")" + std::string(65, 'a') + R"(", "source": "a:"}])"),
       "/cameras/0/name", "must be 1 to 64 characters"},
      {"camera_name_not_a_string", B(R"("cameras": [{"name": 7, "source": "a:"}])"),
       "/cameras/0/name", "expected a string"},
      {"camera_name_twice",
       B(R"("cameras": [{"name": "floor", "source": "a:"}, {"name": "floor", "source": "b:"}])"),
       "/cameras/1/name", R"(duplicate camera name "floor" (also /cameras/0/name))"},
      {"camera_name_is_an_earlier_default",
       B(R"("cameras": [{"source": "a:"}, {"name": "camera-0", "source": "b:"}])"),
       "/cameras/1/name", R"(duplicate camera name "camera-0" (also /cameras/0 by default))"},
      {"camera_default_name_taken",
       B(R"("cameras": [{"name": "camera-1", "source": "a:"}, {"source": "b:"}])"), "/cameras/1",
       R"(its default name "camera-1" is taken (/cameras/0/name); give this camera a "name")"},
      {"camera_unknown_key", B(R"("cameras": [{"nmae": "x", "source": "a:"}])"), "/cameras/0/nmae",
       R"(did you mean "name")"},
  };
}

class BrokenScene : public ::testing::TestWithParam<Broken> {};

TEST_P(BrokenScene, IsRefusedWithFileAndPath) {
  const Broken& c = GetParam();
  const std::string source = std::string("broken/") + c.name + ".json";
  throng::sim::Result<SceneDesc> r = SceneDesc{};
  ASSERT_NO_THROW(r = parse_scene(c.json, source));
  ASSERT_FALSE(r.ok()) << "accepted:\n" << c.json;
  EXPECT_EQ(r.error().code, c.code);
  const std::string& msg = r.error().message;
  EXPECT_TRUE(starts_with(msg, source + ": " + c.path + ": ")) << msg;
  EXPECT_NE(msg.find(c.what), std::string::npos) << msg;
}

INSTANTIATE_TEST_SUITE_P(Table, BrokenScene, ::testing::ValuesIn(broken_cases()),
                         [](const ::testing::TestParamInfo<Broken>& p) {
                           return std::string(p.param.name);
                         });

// The table's scenes differ from valid ones only in the broken field: the same scenes with the
// field fixed load, so each case tests the check it names and not a typo in the case.
TEST(SceneLoader, BrokenCasesHaveValidNeighbours) {
  const std::string valid = S("{" + kArea + R"(, "initial": 5, "rate": 1.5,
                                "groups": {"sizes": [1, 2, 3], "weights": [0.5, 0.3, 0.2]}})");
  auto r = parse_scene(valid, "valid.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->spawners.size(), 1u);
  auto walls = parse_with_bounds(
      R"("walls": [{"segment": [[0, 1], [10, 1]]}, {"rect": {"min": [5, 5], "max": [7, 7]}}],
         )" +
      kGP + R"(, "spawners": [{"area": {"circle": {"center": [3, 6], "radius": 1.5}}}])");
  ASSERT_TRUE(walls.ok()) << walls.error().message;
  auto syntax = parse_scene("{\n  " + std::string(kBounds) + "\n}", "valid.json");
  ASSERT_TRUE(syntax.ok()) << syntax.error().message;
}

TEST(SceneLoader, CamerasAreNamedOrNamedByTheirPlace) {
  const std::string longest(64, 'z');
  auto r = parse_with_bounds(R"("cameras": [{"source": "v4l2:/dev/video0"},
                                            {"name": "Floor.north_2-b", "source": "b:"},
                                            {"source": "c:"},
                                            {"name": ")" +
                             longest + R"(", "source": "d:"}])");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->cameras.size(), 4u);
  EXPECT_EQ(r->cameras[0].name, "camera-0");  // not made from the source: a scene's names
  EXPECT_EQ(r->cameras[1].name, "Floor.north_2-b");
  EXPECT_EQ(r->cameras[2].name, "camera-2");  // its place in the list, named ones counted
  EXPECT_EQ(r->cameras[3].name, longest);
  EXPECT_EQ(r->cameras[0].source, "v4l2:/dev/video0");
}

TEST(SceneLoader, ReadsFusionAndGame) {
  auto r = parse_with_bounds(R"("goals": [{"name": "out", "rect": {"min": [0, 4], "max": [1, 6]}},
                                            {"name": "door", "rect": {"min": [9, 4], "max": [10, 6]}}],
      "plans": [{"name": "p", "goals": ["out"]}],
      "fusion": {"late": 0.25, "ghost_timeout": 3, "merge": 0.5, "ghost_horizon": 1.5},
      "game": {"mode": "evacuation", "teams": {"size": 2, "disband_delay": 1, "plan": "p"},
               "players": {"max_speed": 2, "max_accel": 3},
               "installation": {"reaction": "evade", "evade_radius": 2},
               "herding": {"zones": [{"name": "pen", "circle": {"center": [5, 5], "radius": 1}, "team": 2}],
                           "round_seconds": 30, "rounds": 2, "target_score": 5},
               "evacuation": {"exits": ["door", "out"], "report_interval": 0.5}})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FLOAT_EQ(r->fusion.late_s, 0.25f);
  EXPECT_FLOAT_EQ(r->fusion.ghost_timeout_s, 3.0f);
  EXPECT_FLOAT_EQ(r->fusion.merge_m, 0.5f);
  EXPECT_FLOAT_EQ(r->fusion.ghost_horizon_s, 1.5f);
  const throng::sim::GameDesc& g = r->game;
  EXPECT_EQ(g.mode, throng::sim::GameMode::Evacuation);
  EXPECT_EQ(g.teams.size, 2u);
  EXPECT_EQ(g.teams.plan, 0u);
  EXPECT_FLOAT_EQ(g.players.max_speed, 2.0f);
  EXPECT_EQ(g.installation.reaction, throng::sim::Reaction::Evade);
  ASSERT_EQ(g.herding.zones.size(), 1u);
  EXPECT_EQ(g.herding.zones[0].team, 2);
  EXPECT_TRUE(g.herding.zones[0].area.is_circle());
  EXPECT_EQ(g.herding.rounds, 2u);
  // Each exit gets a sink plan of its own, after the scene's plans.
  ASSERT_EQ(g.evacuation.exits.size(), 2u);
  EXPECT_EQ(g.evacuation.exits[0], 1u);  // "door"
  ASSERT_EQ(r->plans.size(), 3u);
  const auto& plan = r->plans[g.evacuation.exit_plans[0]];
  EXPECT_EQ(plan.name, "evacuate door");
  EXPECT_EQ(plan.end, throng::sim::PlanEnd::Sink);
  EXPECT_EQ(plan.goals, std::vector<uint32_t>{1u});
}

TEST(SceneLoader, ForceParametersBySceneName) {
  throng::sim::ForceParams f;
  EXPECT_TRUE(throng::scene::set_force_param(f, "A", 1234.0).ok());
  EXPECT_FLOAT_EQ(f.A, 1234.0f);
  EXPECT_TRUE(throng::scene::set_force_param(f, "sliding_fix", 0.0).ok());
  EXPECT_FALSE(f.sliding_fix);
  const auto bad = throng::scene::set_force_param(f, "tau", -1.0);
  EXPECT_FALSE(bad.ok());
  EXPECT_FLOAT_EQ(f.tau, throng::sim::ForceParams{}.tau);  // unchanged
  const auto unknown = throng::scene::set_force_param(f, "gravity", 9.8);
  EXPECT_EQ(unknown.code, throng::sim::ErrorCode::NotFound);
  EXPECT_NE(unknown.message.find("beta1"), std::string::npos) << unknown.message;
}

// The example in docs/scenes.md (its first json block) is a valid scene.
TEST(SceneLoader, DocumentedExampleLoads) {
  std::ifstream in(std::string(THRONG_SOURCE_DIR) + "/docs/scenes.md");
  ASSERT_TRUE(in.good());
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t begin = doc.find("```json\n");
  ASSERT_NE(begin, std::string::npos);
  const size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  auto r = parse_scene(doc.substr(begin + 8, end - begin - 8), "docs/scenes.md");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, "example");
  EXPECT_EQ(r->walls.size(), 4u + 4u + 1u);
  ASSERT_EQ(r->spawners.size(), 1u);
  EXPECT_EQ(r->spawners[0].initial, 50u);
  EXPECT_EQ(r->plans[0].goals, (std::vector<uint32_t>{1, 0}));
}

// ---- Files ------------------------------------------------------------------------------------

TEST(SceneLoader, MissingFileIsNotFound) {
  const std::string path = scene_path("no_such_scene.json");
  auto r = load_scene_file(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NotFound);
  EXPECT_TRUE(starts_with(r.error().message, path + ": ")) << r.error().message;
}

TEST(SceneLoader, DirectoryIsNotAScene) {
  auto r = load_scene_file(scene_path(""));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NotFound);
}

TEST(SceneLoader, FileErrorsNameTheFile) {
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("throng_scene_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "bad.json").string();
  {
    std::ofstream out(path);
    out << "{\n  \"bounds\": {\"min\": [0, 0], \"max\": [10, 10]},\n"
           "  \"spawners\": [{\"area\": {\"rect\": {\"min\": [1, 1], \"max\": [2]}}}]\n}\n";
  }
  auto r = load_scene_file(path);
  std::filesystem::remove_all(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidScene);
  EXPECT_EQ(r.error().message.rfind(path + ": /spawners/0/area/rect/max: ", 0), 0u)
      << r.error().message;
}

// Any prefix of a real scene, and any single byte changed, gives a scene or an error with the
// file name, never an exception.
TEST(SceneLoader, DamagedInputNeverThrows) {
  std::ifstream in(scene_path("hall.json"));
  ASSERT_TRUE(in.good());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(text.size(), 1000u);
  size_t refused = 0;
  size_t tried = 0;
  auto check = [&](const std::string& t) {
    ++tried;
    throng::sim::Result<SceneDesc> r = SceneDesc{};
    ASSERT_NO_THROW(r = parse_scene(t, "damaged.json"));
    if (!r.ok()) {
      ++refused;
      EXPECT_EQ(r.error().code, ErrorCode::InvalidScene);
      EXPECT_TRUE(starts_with(r.error().message, "damaged.json: /")) << r.error().message;
    }
  };
  // Every prefix that stops before the closing brace is refused.
  const size_t last_brace = text.rfind('}');
  for (size_t n = 0; n < last_brace; n += 7) check(text.substr(0, n));
  EXPECT_EQ(refused, tried);
  const char replacements[] = {'"', '}', ']', ',', '-', '9', 'x', '\0'};
  for (size_t i = 0; i < text.size(); i += 13) {
    std::string t = text;
    t[i] = replacements[(i / 13) % sizeof(replacements)];
    check(t);
  }
}

}  // namespace
