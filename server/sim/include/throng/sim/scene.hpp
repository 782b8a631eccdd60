#pragma once
// A scene as plain data: the floor, its walls, where people come from and where they go.
// content/scenes/*.json is parsed into this by throng::scene (server/scene); tests and
// benchmarks also build it directly. Units: metres, seconds. y grows "north".

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "throng/sim/area.hpp"
#include "throng/sim/game_desc.hpp"
#include "throng/sim/params.hpp"
#include "throng/sim/vec2.hpp"

namespace throng::sim {

struct WallSegment {
  Vec2 a;
  Vec2 b;
};

struct GoalDesc {
  std::string name;
  Area area;
  // The navigation field of this goal covers field_bounds (default: the scene bounds).
  std::optional<Rect> field_bounds;
};

// What a group does with its goals. A plan is a list of goal indices.
enum class PlanOrder : uint8_t { Sequence, Random };
enum class PlanEnd : uint8_t {
  Loop,  // start over (Random never ends)
  Sink,  // agents leave the world on entering the last goal
  Stop,  // stand at the last goal
};

struct PlanDesc {
  std::string name;
  std::vector<uint32_t> goals;  // indices into SceneDesc::goals
  PlanOrder order = PlanOrder::Sequence;
  PlanEnd end = PlanEnd::Loop;
  bool respawn = false;    // Sink: re-enter at the spawner's area
  float dwell_min = 0.0f;  // s, time a group stands at a goal before the next
  float dwell_max = 0.0f;
};

// Group-size distribution: P(size = sizes[i]) proportional to weights[i].
struct GroupSizes {
  std::vector<uint32_t> sizes{1};
  std::vector<float> weights{1.0f};
};

struct SpawnerDesc {
  std::string name;
  Area area;
  uint32_t plan = 0;     // index into SceneDesc::plans
  uint32_t initial = 0;  // agents placed at load
  float rate = 0.0f;     // agents per second afterwards (0: none)
  uint32_t total = 0;    // cap on agents emitted by rate (0: no cap)
  GroupSizes groups;
};

struct CrowdDesc {
  float speed_mean = 1.3f;  // m/s, desired speed v0 ~ N(mean, sd) [H2000, issue]
  float speed_sd = 0.2f;
  float speed_min = 0.5f;  // truncation of the normal draw
  float speed_max = 2.1f;
  float radius_min = 0.25f;  // m, body radius ~ U(min, max) [H2000]
  float radius_max = 0.35f;
  float tracked_radius = 0.3f;  // m, for tracked and remote agents
};

// A camera watching the floor (vision stage, server/vision): its source URI, its camera file
// (image -> floor calibration) and the vision configuration. The simulator ignores cameras;
// the server runs one vision thread per camera. Paths are resolved against the scene file's
// folder by the loader; empty camera_file: the source calibrates itself (synthetic:).
struct CameraDesc {
  std::string source;
  std::string camera_file;
  std::string vision_config;
  // Unique within the scene and URL-safe (throng/scene/camera_name.hpp); the loader gives an
  // unnamed camera "camera-<index>". Last, so that initialisers of the other three still fit.
  std::string name;
};

struct SceneDesc {
  std::string name;
  Rect bounds;
  std::vector<WallSegment> walls;
  std::vector<GoalDesc> goals;
  std::vector<PlanDesc> plans;
  std::vector<SpawnerDesc> spawners;
  CrowdDesc crowd;
  SimParams sim;
  float field_resolution = 0.5f;  // m, cell size of navigation fields
  std::vector<CameraDesc> cameras;
  FusionDesc fusion;  // game_desc.hpp: read by server/fusion and server/game, not the simulator
  GameDesc game;
};

}  // namespace throng::sim
