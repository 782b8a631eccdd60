#pragma once
// Fusion: the tracks of one or more cameras become Tracked agents of the world, tick by tick
// (docs/fusion.md). Vision and simulation run asynchronously (the seed paper's future work):
// every tick the caller hands over the newest track set of each camera with its age, and
// Fusion maps tracks to people, people to agents.
//
//   camera A tracks ─┐   associate (known ids, then       ┌─ seen: agent Tracked, follows the
//   camera B tracks ─┼─▶ nearest-first by position, one ─▶┤  mean of its cameras' tracks
//   ...              ┘   to one per camera)               └─ unseen: ghost (Virtual, walks on
//                                                            by social force) until it comes
//                                                            back or times out
//
// Determinism: update() is a pure function of its own state, the world's state and the input.
// It iterates only in sorted orders (cameras by name, tracks by id, people by id), reads no
// clock (ages come from the caller, times from World::time()), and draws no random numbers, so
// record/replay reproduces the world bit for bit.
//
// Threading: none; call it from the thread that steps the world.

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "throng/sim/game_desc.hpp"
#include "throng/sim/scene.hpp"
#include "throng/sim/vec2.hpp"
#include "throng/sim/world.hpp"

namespace throng::fusion {

enum class TrackState : uint8_t { Tentative = 0, Confirmed = 1, Lost = 2 };  // as the wire

// One track as a camera reports it: floor metres and metres per second, at the capture time.
struct TrackObs {
  uint32_t id = 0;  // unique within its camera (until the camera restarts)
  TrackState state = TrackState::Confirmed;
  float x = 0, y = 0, vx = 0, vy = 0;
};

// One camera's tracks at one capture time.
struct TrackSet {
  std::string camera;     // camera name, unique per camera
  uint32_t sequence = 0;  // increases with every new set of that camera; a decrease is a restart
  double age_s = 0;       // capture -> tick time, computed by the caller (negative: taken as 0)
  std::vector<TrackObs> tracks;
};

// The newest set of each camera known at this tick (the same sequence as last tick when
// nothing new came, with a larger age). A camera may also simply be left out.
struct TickTracks {
  std::vector<TrackSet> cameras;
};

struct Person {
  uint32_t id = 0;  // stable for the person's whole stay, across ghosting and handovers
  sim::AgentId agent;
  bool ghost = false;
  double ghost_since_s = 0;  // world time it became a ghost (valid while ghost)
  uint32_t cameras = 0;      // how many cameras see it this tick (0: ghost)
  uint32_t camera_mask = 0;  // bit i: camera i of camera_names() sees it (first 32 cameras)
  sim::Vec2 position;        // the agent's position after this update (what the world shows)
  sim::Vec2 velocity;        // its velocity
  sim::Vec2 target;          // mean of the cameras' extrapolated tracks (last seen, for ghosts)
  double last_seen_s = 0;    // world time of the last tick a camera saw it
};

struct PersonEvent {
  enum class Kind : uint8_t { Appeared, Ghosted, Returned, Removed };
  Kind kind = Kind::Appeared;
  uint32_t person = 0;
  sim::AgentId agent;
  sim::Vec2 where;
};

class Fusion {
public:
  Fusion(const sim::FusionDesc& desc, const sim::SceneDesc& scene);

  // Once per tick, before World::step().
  void update(sim::World& world, const TickTracks& input);

  [[nodiscard]] std::span<const Person> people() const { return people_; }  // sorted by id
  [[nodiscard]] const Person* find(uint32_t person) const;
  std::vector<PersonEvent> take_events();  // since the last call, in order
  [[nodiscard]] bool is_ghost(sim::AgentId agent) const;
  [[nodiscard]] bool is_person(sim::AgentId agent) const;
  [[nodiscard]] size_t tracked_count() const;
  [[nodiscard]] size_t ghost_count() const;
  // Camera names in order of first appearance (the bits of Person::camera_mask).
  [[nodiscard]] std::span<const std::string> camera_names() const { return camera_names_; }

  // Removes every person's agent from the world, with Removed events (camera config change).
  void clear(sim::World& world);
  // The world was rebuilt (operator reset): drops all state without touching any world.
  // Pending events are dropped too; person ids keep counting up.
  void forget();

  struct Stats {
    uint64_t appeared = 0;
    uint64_t ghosted = 0;
    uint64_t returned = 0;
    uint64_t removed = 0;
    uint64_t merged = 0;        // a camera's new track joined a person another camera sees
    uint64_t handovers = 0;     // a camera lost a person another camera still sees
    uint64_t rejected = 0;      // tracks refused: non-finite, outside the bounds, > 15 m/s
    uint64_t reassociated = 0;  // a new track id taken as a known person (returns included)
  };
  [[nodiscard]] Stats stats() const { return stats_; }
  [[nodiscard]] const sim::FusionDesc& desc() const { return desc_; }

private:
  struct Camera {
    uint32_t index = 0;  // position in camera_names_
    bool seen = false;   // a set has been seen (sequence valid)
    uint32_t sequence = 0;
    std::map<uint32_t, uint32_t> bound;  // track id -> person id
  };
  struct Obs {  // one camera's view of one person this tick
    uint32_t camera;
    uint32_t track;
    sim::Vec2 p, v;  // extrapolated to the tick time
  };
  struct State {            // per person, parallel to people_
    sim::Vec2 heading;      // ghost: unit direction it walks
    float ghost_speed = 0;  // ghost: desired speed
    bool fresh = false;     // spawned this tick, on its track
    std::vector<Obs> obs;   // this tick's observations, in camera processing order
    std::vector<std::pair<uint32_t, uint32_t>> last_key;  // last tick's (camera, track)s
  };

  Person* find_mut(uint32_t person);
  size_t index_of(uint32_t person) const;
  Camera& camera(const std::string& name);
  void unbind_person(uint32_t person);
  void remove_at(sim::World& world, size_t i, bool despawn);
  void emit(PersonEvent::Kind kind, const Person& p, sim::Vec2 where);
  void follow(sim::World& world, size_t i, double dt);
  void ghost_step(sim::World& world, size_t i, double now);
  void rebuild_agent_index();

  sim::FusionDesc desc_;
  sim::Rect bounds_;
  float speed_max_;
  float speed_mean_;
  std::vector<Person> people_;  // sorted by id (ids only grow)
  std::vector<State> state_;
  std::map<std::string, Camera> cameras_;
  std::vector<std::string> camera_names_;
  std::map<uint64_t, bool> agents_;  // packed agent id -> ghost
  std::vector<PersonEvent> events_;
  uint32_t next_id_ = 1;
  Stats stats_;
};

}  // namespace throng::fusion
