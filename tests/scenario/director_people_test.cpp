// Tracked people through the director, as clients see them on the wire: a ghost keeps its
// wire id and its team while the camera is late and slides back without a jump; a ghost that
// never returns times out (TrackLost) and its team disbands after the delay; teammates walk
// behind a tracked leader; a camera that fails turns everybody into ghosts and the show
// recovers when it comes back with new track ids.

#include <gtest/gtest.h>

#include "scenario/director_support.hpp"

namespace throng::test {
namespace {

constexpr float kMaxJump = 0.5f;  // m per tick: the continuity requirement

// A 30 x 20 m room with a crowd of 16 standing round the middle (free agents to recruit).
SceneDesc people_scene() {
  SceneDesc s = walled_scene("director people", {{0, 0}, {30, 20}});
  s.goals.push_back({"middle", Area::make_circle({15, 10}, 3.0f), std::nullopt});
  s.plans.push_back(make_plan("stay", {0}));
  s.spawners.push_back(make_spawner("crowd", Area::make_rect({10, 5}, {20, 15}), 16));
  s.game.teams.size = 3;
  s.game.teams.disband_delay_s = 2.0f;
  s.game.installation.reaction = sim::Reaction::Evade;  // no curious ring to disturb the team
  s.fusion.ghost_timeout_s = 3.0f;
  return s;
}

// One person walking east at 1.2 m/s along y = 10 from x = 5; the camera publishes every
// second tick, stalls over [stall_from, stall_to) s, then publishes again with track id
// `returning` (the same id, or a new one to re-associate by position). After `give_up_at` the
// camera sees nobody: the person left.
struct Walk {
  double stall_from = 2.0, stall_to = 3.5, give_up_at = 1e9;
  uint32_t returning = 7;
};

struct WalkResult {
  float worst_step = 0;
  size_t ghost_ticks = 0;
  uint32_t wire = 0;
  uint8_t team = 0;
  std::vector<uint32_t> member_wires;
};

WalkResult walk(Show& show, const Walk& plan, double seconds) {
  game::Director& d = show.d();
  const SceneDesc& scene = d.world().scene();
  const double dt = scene.sim.dt;
  // 1.2 m/s, then 0.8 m/s from the stall on: the ghost walks on at 1.2 m/s, so the track
  // comes back about 0.6 m behind it and the agent has to slide back.
  const auto speed = [&](double t) { return t < plan.stall_from ? 1.2f : 0.8f; };
  const auto truth = [&](double t) {
    const double t1 = std::min(t, plan.stall_from);
    return Vec2{static_cast<float>(5.0 + 1.2 * t1 + 0.8 * (t - t1)), 10.0f};
  };
  Camera cam{"cam", dt};
  WalkResult r;
  AgentId agent;
  std::optional<Vec2> last;
  const auto ticks = static_cast<uint64_t>(std::lround(seconds / dt));
  for (uint64_t tick = 0; tick < ticks; ++tick) {
    const double t = static_cast<double>(tick) * dt;
    const bool stalled = t >= plan.stall_from && t < plan.stall_to;
    if (!stalled && tick % 2 == 0) {
      if (t >= plan.give_up_at) {
        cam.publish(tick, {});
      } else {
        cam.publish(
            tick, {track(t < plan.stall_to ? 7 : plan.returning, truth(t), Vec2{speed(t), 0.0f})});
      }
    }
    show.tick({}, cam.at(tick));
    if (tick == 0) {
      EXPECT_EQ(d.fusion().people().size(), 1u);
      if (d.fusion().people().empty()) return r;
      agent = d.fusion().people()[0].agent;
      r.wire = d.bridge().wire_id(agent);
      r.team = d.teams().team_of(agent).value_or(0);
      EXPECT_NE(r.team, 0) << "a tracked person leads a team";
      if (const game::Team* team = d.teams().find(r.team)) {
        for (const AgentId m : team->members) r.member_wires.push_back(d.bridge().wire_id(m));
      }
    }
    if (!d.world().alive(agent)) break;  // timed out: the caller looks at what follows
    const Vec2 now = *d.world().position(agent);
    if (last) r.worst_step = std::max(r.worst_step, dist(*last, now));
    last = now;
    // The wire: the same id, kind Tracked, the ghost flag exactly while fusion says ghost,
    // the same team, the team whole.
    const auto view = d.snapshot();
    const protocol::AgentState* a = on_wire(*view, r.wire);
    EXPECT_TRUE(a) << "t " << t;
    if (!a) return r;
    EXPECT_EQ(a->kind, static_cast<uint8_t>(protocol::WireKind::Tracked)) << "t " << t;
    const bool ghost = (a->flags & protocol::kFlagGhost) != 0;
    EXPECT_EQ(ghost, d.fusion().is_ghost(agent)) << "t " << t;
    EXPECT_EQ(a->team, r.team) << "t " << t;
    EXPECT_EQ(wire_team_size(*view, r.team), 1 + scene.game.teams.size) << "t " << t;
    if (ghost) {
      ++r.ghost_ticks;
      // Ghost only once the set is older than late_s, and only until the camera is back.
      // (A person missing from a fresh set is a ghost at once.)
      EXPECT_GT(t, std::min(plan.stall_from + scene.fusion.late_s, plan.give_up_at) - 2 * dt)
          << "t " << t;
      if (t < plan.give_up_at) {
        EXPECT_LT(t, plan.stall_to + 2 * dt) << "t " << t;
      }
    }
  }
  return r;
}

void late_then_back(uint32_t returning) {
  Show show(people_scene());
  ASSERT_TRUE(show.director);
  Walk plan;
  plan.returning = returning;
  const WalkResult r = walk(show, plan, 6.0);
  // Late over [2.5, 3.5) s: about 60 ticks as a ghost.
  EXPECT_GT(r.ghost_ticks, 50u);
  EXPECT_LT(r.ghost_ticks, 70u);
  EXPECT_LE(r.worst_step, kMaxJump);
  game::Director& d = show.d();
  ASSERT_EQ(d.fusion().people().size(), 1u);
  EXPECT_FALSE(d.fusion().people()[0].ghost);
  EXPECT_EQ(d.census().tracked, 1u);
  EXPECT_EQ(count_kind(show.events, protocol::EventKind::Ghost), 1u);
  EXPECT_EQ(count_kind(show.events, protocol::EventKind::TrackLost), 0u);
  // Back on the track at the last tick (the set's extrapolation): 5 + 1.2 * 2 + 0.8 (t - 2).
  const Vec2 at = *d.world().position(d.fusion().people()[0].agent);
  const double t = d.world().time() - d.world().scene().sim.dt;
  EXPECT_NEAR(at.x, static_cast<float>(5.0 + 2.4 + 0.8 * (t - 2.0)), 0.05f);
}

TEST(DirectorPeople, GhostKeepsWireIdAndTeamAndReturnsToTheSameTrackWithoutJump) {
  late_then_back(7);
}

TEST(DirectorPeople, GhostReassociatedToANewTrackIdKeepsWireIdAndTeam) {
  late_then_back(8);
}

TEST(DirectorPeople, GhostThatNeverReturnsTimesOutAndItsTeamDisbands) {
  const SceneDesc scene = people_scene();
  Show show(scene);
  ASSERT_TRUE(show.director);
  game::Director& d = show.d();
  Walk plan;
  plan.stall_from = 1e9;
  plan.give_up_at = 2.0;  // the camera sees nobody from 2 s: Lost at once, timeout 3 s later
  WalkResult r = walk(show, plan, 5.5);
  ASSERT_NE(r.team, 0);
  EXPECT_GT(r.ghost_ticks, 150u);  // ghost from 2 s to the timeout at ~5 s
  EXPECT_LE(r.worst_step, kMaxJump);
  EXPECT_TRUE(d.fusion().people().empty()) << "ghost_timeout passed";
  EXPECT_EQ(d.census().ghosts, 0u);
  EXPECT_EQ(d.census().tracked, 0u);
  EXPECT_FALSE(d.bridge().agent_of(r.wire)) << "the person's agent is gone";
  ASSERT_EQ(count_kind(show.events, protocol::EventKind::TrackLost), 1u);
  const auto lost = std::find_if(show.events.begin(), show.events.end(), [](const auto& e) {
    return e.kind == protocol::EventKind::TrackLost;
  });
  EXPECT_EQ(lost->agent_id, r.wire);
  // Within the disband delay the teammates still wear the team; after it, the crowd's 0.
  const auto wire_teams = [&] {
    std::vector<int> teams;
    const auto view = d.snapshot();
    for (const uint32_t w : r.member_wires) {
      const auto* a = on_wire(*view, w);
      teams.push_back(a ? a->team : -1);
    }
    return teams;
  };
  ASSERT_EQ(r.member_wires.size(), scene.game.teams.size);
  const std::vector<int> still(r.member_wires.size(), r.team);
  show.tick();
  EXPECT_EQ(wire_teams(), still);
  for (int k = 0; k < static_cast<int>((scene.game.teams.disband_delay_s + 0.2) / scene.sim.dt);
       ++k)
    show.tick();
  // Recruited teammates go back to the crowd (team 0); any the team had to spawn leave with
  // it (-1: not on the wire any more).
  const std::vector<int> after = wire_teams();
  for (const int t : after) EXPECT_TRUE(t == 0 || t == -1) << t;
  EXPECT_GE(std::count(after.begin(), after.end(), 0), 1)
      << "the recruited teammates went back into the crowd";
  EXPECT_FALSE(d.teams().find(r.team));
}

// A tracked person walking at 1.2 m/s for 10 s: its four teammates (recruited from the crowd
// around it, none spawned) walk with it, behind it.
TEST(DirectorPeople, TeamFormsBehindAWalkingTrackedLeader) {
  SceneDesc scene = walled_scene("director formation", {{0, 0}, {40, 20}});
  scene.goals.push_back({"corner", Area::make_circle({36, 17}, 1.5f), std::nullopt});
  scene.plans.push_back(make_plan("away", {0}));
  scene.spawners.push_back(make_spawner("near", Area::make_rect({2, 7}, {8, 13}), 8));
  scene.game.teams.size = 4;
  scene.game.installation.reaction = sim::Reaction::Evade;
  Show show(scene);
  ASSERT_TRUE(show.director);
  game::Director& d = show.d();
  const double dt = scene.sim.dt;
  const Vec2 v{1.2f, 0.0f};
  Camera cam{"cam", dt};
  std::vector<AgentId> members;
  AgentId leader;
  float worst = 0;
  double behind_sum = 0;
  int samples = 0, behind = 0;
  for (uint64_t tick = 0; tick < static_cast<uint64_t>(10.0 / dt); ++tick) {
    const double t = static_cast<double>(tick) * dt;
    const Vec2 truth{5.0f + v.x * static_cast<float>(t), 10.0f};
    if (tick % 2 == 0) cam.publish(tick, {track(3, truth, v)});
    show.tick({}, cam.at(tick));
    if (tick == 0) {
      ASSERT_EQ(d.fusion().people().size(), 1u);
      leader = d.fusion().people()[0].agent;
      const game::Team* team = d.teams().find(*d.teams().team_of(leader));
      ASSERT_TRUE(team);
      members = team->members;
      EXPECT_EQ(team->recruited, 4u) << "free agents nearby come first";
      EXPECT_EQ(team->spawned, 0u);
    }
    if (t < 4.0 || tick % 30 != 0) continue;  // formed; twice a second
    const Vec2 at = *d.world().position(leader);
    for (const AgentId m : members) {
      ASSERT_TRUE(d.world().alive(m));
      const Vec2 rel = *d.world().position(m) - at;
      worst = std::max(worst, sim::length(rel));
      behind_sum += rel.x;  // projection on the leader's velocity (+x)
      behind += rel.x < 0.0f;
      ++samples;
    }
  }
  ASSERT_GT(samples, 0);
  const double mean_behind = behind_sum / samples;
  const double share_behind = static_cast<double>(behind) / samples;
  // Measured (Release, GCC, one thread, 4..10 s twice a second): farthest teammate 2.09 m
  // from the leader, mean projection on its velocity -1.40 m, every sample behind (100%).
  // The thresholds leave about a factor of two.
  EXPECT_LT(worst, 4.0f) << "within a few metres";
  EXPECT_LT(mean_behind, -0.7) << "behind the leader on average";
  EXPECT_GT(share_behind, 0.8) << "most of them behind";
  const game::Team* team = d.teams().find(*d.teams().team_of(leader));
  ASSERT_TRUE(team);
  EXPECT_EQ(team->members, members) << "the same four all the way";
}

// Two people walking; the camera freezes (the same set, ageing) for 3 s: both are ghosts and
// the world keeps stepping. Then it comes back with new track ids (a restarted tracker) at the
// people's positions: both are re-associated, tracked again under the same wire ids.
TEST(DirectorPeople, CameraFailureMakesGhostsAndRecoveryReassociatesThem) {
  const SceneDesc scene = people_scene();
  Show show(scene);
  ASSERT_TRUE(show.director);
  game::Director& d = show.d();
  const double dt = scene.sim.dt;
  const Vec2 va{1.0f, 0.0f}, vb{0.0f, -0.8f};
  const auto pa = [&](double t) { return Vec2{4.0f + va.x * static_cast<float>(t), 16.0f}; };
  const auto pb = [&](double t) { return Vec2{25.0f, 16.0f + vb.y * static_cast<float>(t)}; };
  Camera cam{"cam", dt};
  const double fail_from = 1.5, fail_to = 4.5;
  std::vector<uint32_t> wires;
  uint64_t world_tick_at_fail = 0;
  std::vector<Vec2> at_fail;
  float worst_step = 0;
  std::vector<Vec2> last;
  for (uint64_t tick = 0; tick < static_cast<uint64_t>(6.0 / dt); ++tick) {
    const double t = static_cast<double>(tick) * dt;
    const bool failed = t >= fail_from && t < fail_to;
    const uint32_t base = t < fail_to ? 1 : 101;  // the tracker restarted: new ids
    if (!failed && tick % 2 == 0) {
      cam.publish(tick, {track(base, pa(t), va), track(base + 1, pb(t), vb)});
    }
    show.tick({}, cam.at(tick));
    if (tick == 0) {
      ASSERT_EQ(d.fusion().people().size(), 2u);
      for (const fusion::Person& p : d.fusion().people()) {
        wires.push_back(d.bridge().wire_id(p.agent));
      }
    }
    ASSERT_EQ(d.fusion().people().size(), 2u) << "t " << t;
    std::vector<Vec2> now;
    for (const fusion::Person& p : d.fusion().people()) now.push_back(*d.world().position(p.agent));
    for (size_t k = 0; k < now.size() && k < last.size(); ++k) {
      worst_step = std::max(worst_step, dist(now[k], last[k]));
    }
    last = now;
    if (std::abs(t - fail_from) < 0.5 * dt) {
      world_tick_at_fail = d.world().tick();
      at_fail = now;
    }
    if (std::abs(t - (fail_to - 0.1)) < 0.5 * dt) {
      // Three seconds without news: both ghosts, nobody tracked, the world stepped on.
      const auto c = d.census();
      EXPECT_EQ(c.ghosts, 2u);
      EXPECT_EQ(c.tracked, 0u);
      EXPECT_GT(d.world().tick(), world_tick_at_fail + 150);
      for (size_t k = 0; k < 2; ++k) {
        EXPECT_GT(dist(now[k], at_fail[k]), 1.5f) << "ghost " << k << " walked on";
      }
      const auto view = d.snapshot();
      for (const uint32_t w : wires) {
        const auto* a = on_wire(*view, w);
        ASSERT_TRUE(a);
        EXPECT_TRUE(a->flags & protocol::kFlagGhost);
        EXPECT_EQ(a->kind, static_cast<uint8_t>(protocol::WireKind::Tracked));
      }
    }
  }
  const auto c = d.census();
  EXPECT_EQ(c.tracked, 2u);
  EXPECT_EQ(c.ghosts, 0u);
  EXPECT_GE(d.fusion().stats().reassociated, 2u);
  EXPECT_EQ(d.fusion().stats().appeared, 2u) << "nobody new: the same two people";
  EXPECT_LE(worst_step, kMaxJump);
  const auto view = d.snapshot();
  for (size_t k = 0; k < 2; ++k) {
    const fusion::Person& p = d.fusion().people()[k];
    EXPECT_EQ(d.bridge().wire_id(p.agent), wires[k]) << "the same wire id after recovery";
    const auto* a = on_wire(*view, wires[k]);
    ASSERT_TRUE(a);
    EXPECT_FALSE(a->flags & protocol::kFlagGhost);
  }
  EXPECT_LT(dist(*d.world().position(d.fusion().people()[0].agent), pa(d.world().time() - dt)),
            0.1f);
  EXPECT_LT(dist(*d.world().position(d.fusion().people()[1].agent), pb(d.world().time() - dt)),
            0.1f);
  EXPECT_EQ(count_kind(show.events, protocol::EventKind::TrackLost), 0u);
}

}  // namespace
}  // namespace throng::test
