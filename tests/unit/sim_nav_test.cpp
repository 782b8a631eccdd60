// Navigation fields: paths go around walls and through doors.

#include <gtest/gtest.h>

#include <cmath>

#include "nav_field.hpp"
#include "walls.hpp"

using namespace throng::sim;

namespace {
// A 20 x 10 m floor split by a wall at x = 10 with a 2 m door at y in [1, 3].
WallArrays split_with_door() {
  WallArrays w;
  w.push({{10, 3}, {10, 10}});
  w.push({{10, 0}, {10, 1}});
  return w;
}
}  // namespace

TEST(Walls, SegmentIntersection) {
  EXPECT_TRUE(segments_intersect({0, 0}, {2, 2}, {0, 2}, {2, 0}));
  EXPECT_FALSE(segments_intersect({0, 0}, {1, 0}, {0, 1}, {1, 1}));
  EXPECT_TRUE(segments_intersect({0, 0}, {1, 0}, {1, -1}, {1, 1}));  // touching counts
  const Vec2 q = closest_on_segment({5, 3}, {0, 0}, {10, 0});
  EXPECT_FLOAT_EQ(q.x, 5.0f);
  EXPECT_FLOAT_EQ(q.y, 0.0f);
}

TEST(NavField, LeadsThroughTheDoorNotIntoTheWall) {
  const WallArrays walls = split_with_door();
  const NavField f =
      NavField::build({{0, 0}, {20, 10}}, 0.25f, Area::make_rect({17, 7}, {19, 9}), walls);
  // From (5, 8), straight at the goal is +x; the door is down at y = 2: the path heads down.
  const Vec2 d = f.direction({5, 8});
  EXPECT_LT(d.y, -0.3f) << d.x << "," << d.y;
  // Walking distance through the door exceeds the straight line (12 m).
  EXPECT_GT(f.distance({5, 8}), 16.0f);
  // In the doorway the field points through it (+x).
  EXPECT_GT(f.direction({9.5f, 2.0f}).x, 0.7f);
  // Inside the goal: no direction, zero distance.
  EXPECT_EQ(f.distance({18, 8}), 0.0f);
}

TEST(NavField, UnreachableRegionHasNoDirection) {
  WallArrays walls = split_with_door();
  walls.push({{10, 1}, {10, 3}});  // close the door
  const NavField f =
      NavField::build({{0, 0}, {20, 10}}, 0.25f, Area::make_rect({17, 7}, {19, 9}), walls);
  EXPECT_TRUE(std::isinf(f.distance({5, 5})));
  const Vec2 d = f.direction({5, 5});
  EXPECT_EQ(d.x, 0.0f);
  EXPECT_EQ(d.y, 0.0f);
}

TEST(NavField, NeverBlendsDirectionsFromBehindAWall) {
  const WallArrays walls = split_with_door();
  const NavField f =
      NavField::build({{0, 0}, {20, 10}}, 0.25f, Area::make_rect({17, 7}, {19, 9}), walls);
  // Just west of the wall, far from the door: the cells east of the wall point at the goal
  // (east), which from here is into the wall. The blend must ignore them.
  for (float x : {9.80f, 9.90f, 9.95f, 9.99f}) {
    const Vec2 d = f.direction({x, 8.0f});
    EXPECT_LE(d.x, 0.05f) << "at x = " << x << ": (" << d.x << ", " << d.y << ")";
    EXPECT_LT(d.y, -0.5f) << "at x = " << x << ": should head down towards the door";
  }
}
