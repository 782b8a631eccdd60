#pragma once
// What a scene says about the show around the crowd: fusion of tracked people, leaders and
// their teams, and the game mode with its tunables (docs/game.md). The simulator ignores all of
// it; server/fusion and server/game read it. Parsed from the scene's "fusion" and "game"
// sections (server/scene); the defaults here are what a scene without them gets.

#include <cstdint>
#include <string>
#include <vector>

#include "throng/sim/area.hpp"

namespace throng::sim {

// Tracked people (server/fusion).
struct FusionDesc {
  // People at most at once (tracked and ghosts): a tracker that churns ids, or a hostile
  // vision client, must not fill the world. New tracks beyond it are refused and counted.
  uint32_t max_people = 256;
  // A track's floor position is extrapolated by its velocity to the tick time, at most this
  // far ahead: beyond it a person has more likely turned than walked on straight.
  float max_extrapolation_s = 0.3f;
  // Track sets older than this are late: the people they hold become ghosts until newer data.
  float late_s = 0.5f;
  // A ghost whose track has not come back after this long leaves the world.
  float ghost_timeout_s = 8.0f;
  // A new track within this distance of a ghost's position (both extrapolated to the tick
  // time) is the ghost's person coming back (re-association by position and time).
  float reassociate_m = 1.2f;
  // Per second of ghost time, the re-association radius grows by this much (people walk on).
  float reassociate_growth_mps = 0.5f;
  // Tracks of different cameras closer than this (and moving alike) are one person.
  float merge_m = 0.6f;
  float merge_speed_mps = 0.8f;  // largest velocity difference of tracks merged
  // Ghosts walk on at the speed the track had, at least this (so a stopped person's ghost
  // does not freeze forever) and at most the crowd's speed_max.
  float ghost_min_speed = 0.0f;
  // A ghost is sent straight ahead to the point this many seconds of walking away, refreshed
  // every tick: far enough that it never arrives (and never eases in), near enough that the
  // target stays inside the scene until the person would really have reached a wall.
  float ghost_horizon_s = 2.5f;
  // The agent follows its track's motion exactly, plus at most this much correction per second
  // towards it: a returning ghost, a handover or a track that jumps slides, never teleports.
  float max_correction_mps = 3.0f;
};

// Leaders and their teams (server/game).
struct TeamsDesc {
  uint32_t size = 4;             // virtual teammates per leader (0: no teams)
  float recruit_radius = 6.0f;   // m: free virtual agents this close are recruited first
  bool spawn_missing = true;     // spawn the rest near the leader when too few are free
  float disband_delay_s = 5.0f;  // s after the leader leaves, the team returns to the crowd
  float reform_delay_s = 2.0f;   // s between recruitment attempts for a team short of members
  uint32_t plan = UINT32_MAX;    // plan given to disbanded teammates (none: the first plan)
};

// Remote players' leaders: server-side limits, so a client cannot teleport its leader.
struct PlayersDesc {
  float max_speed = 2.5f;  // m/s
  float max_accel = 4.0f;  // m/s²
};

enum class GameMode : uint8_t { Installation = 0, Herding = 1, Evacuation = 2 };
inline constexpr uint32_t kGameModeCount = 3;

enum class Reaction : uint8_t {
  Evade = 0,    // the crowd keeps its distance from visitors
  Curious = 1,  // nearby agents gather around a visitor who stands still
};

struct InstallationDesc {
  Reaction reaction = Reaction::Curious;
  float evade_radius = 2.5f;     // m: free agents this close to a visitor step away
  float still_speed = 0.2f;      // m/s: a visitor slower than this is standing
  float still_seconds = 2.0f;    // s standing before the curious gather
  float curious_radius = 8.0f;   // m: free agents this close come to look
  uint32_t curious_max = 12;     // at most this many per visitor
  float gather_distance = 1.6f;  // m: the ring they stand on around the visitor
};

struct ZoneDesc {
  std::string name;
  Area area;
  uint8_t team = 0;  // 0: any team may capture here
};

struct HerdingDesc {
  std::vector<ZoneDesc> zones;
  float round_seconds = 90.0f;
  uint32_t rounds = 0;         // 0: rounds follow each other forever
  uint32_t target_score = 0;   // a team reaching it wins the round at once (0: none)
  float break_seconds = 5.0f;  // between rounds
  // s a captured (released) agent cannot be recruited again, so a leader standing by the
  // zone does not take it straight back in
  float captured_cooldown_s = 10.0f;
};

struct EvacuationDesc {
  std::vector<uint32_t> exits;       // goal indices (scene.goals)
  std::vector<uint32_t> exit_plans;  // per exit: a sink plan to it (made by the loader)
  float report_interval_s = 1.0f;    // s between ExitFlow reports
};

struct GameDesc {
  GameMode mode = GameMode::Installation;
  TeamsDesc teams;
  PlayersDesc players;
  InstallationDesc installation;
  HerdingDesc herding;
  EvacuationDesc evacuation;
};

[[nodiscard]] inline const char* mode_name(GameMode m) {
  switch (m) {
    case GameMode::Installation:
      return "installation";
    case GameMode::Herding:
      return "herding";
    case GameMode::Evacuation:
      return "evacuation";
  }
  return "unknown";
}

}  // namespace throng::sim
