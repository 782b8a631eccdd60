#include "throng/fusion/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace throng::fusion {

namespace {

using sim::Vec2;

// The world refuses external states faster than this (World::set_external_state); a track
// that fast is a tracker error, not a person.
constexpr float kMaxTrackSpeed = 15.0f;
// A ghost slower than this stands: a heading from a near-zero velocity is noise.
constexpr float kStandSpeed = 0.05f;

Vec2 clamp_into(const sim::Rect& r, Vec2 p) {
  return {std::clamp(p.x, r.min.x, r.max.x), std::clamp(p.y, r.min.y, r.max.y)};
}

Vec2 clamp_length(Vec2 v, float max_len) {
  const float l = length(v);
  return l > max_len && l > 0.0f ? (max_len / l) * v : v;
}

bool finite(const TrackObs& t) {
  return std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.vx) && std::isfinite(t.vy);
}

// One valid, usable track of this tick, extrapolated to the tick time.
struct Cand {
  uint32_t track;
  TrackState state;
  Vec2 p, v;
  bool used = false;
};

// A possible (track, person) pairing of phase B, ordered nearest first with stable ties.
struct Pair {
  float d;
  uint32_t track_index;
  uint32_t person;
  bool merge;  // the person is seen by another camera this tick (else: unseen or ghost)
  friend bool operator<(const Pair& a, const Pair& b) {
    if (a.d != b.d) return a.d < b.d;
    if (a.track_index != b.track_index) return a.track_index < b.track_index;
    return a.person < b.person;
  }
};

Vec2 mean_p(std::span<const Vec2> ps) {
  Vec2 s{0, 0};
  for (Vec2 p : ps) s = s + p;
  return ps.empty() ? s : (1.0f / static_cast<float>(ps.size())) * s;
}

}  // namespace

Fusion::Fusion(const sim::FusionDesc& desc, const sim::SceneDesc& scene)
    : desc_(desc),
      bounds_(scene.bounds),
      speed_max_(std::min(scene.crowd.speed_max, 10.0f)),
      speed_mean_(std::clamp(scene.crowd.speed_mean, 0.0f, 10.0f)) {}

const Person* Fusion::find(uint32_t person) const {
  const size_t i = index_of(person);
  return i < people_.size() ? &people_[i] : nullptr;
}

Person* Fusion::find_mut(uint32_t person) {
  const size_t i = index_of(person);
  return i < people_.size() ? &people_[i] : nullptr;
}

size_t Fusion::index_of(uint32_t person) const {
  const auto it = std::lower_bound(people_.begin(), people_.end(), person,
                                   [](const Person& p, uint32_t id) { return p.id < id; });
  if (it == people_.end() || it->id != person) return people_.size();
  return static_cast<size_t>(it - people_.begin());
}

Fusion::Camera& Fusion::camera(const std::string& name) {
  auto it = cameras_.find(name);
  if (it == cameras_.end()) {
    Camera c;
    c.index = static_cast<uint32_t>(camera_names_.size());
    camera_names_.push_back(name);
    it = cameras_.emplace(name, c).first;
  }
  return it->second;
}

void Fusion::unbind_person(uint32_t person) {
  for (auto& [name, cam] : cameras_) {
    std::erase_if(cam.bound, [person](const auto& kv) { return kv.second == person; });
  }
}

void Fusion::emit(PersonEvent::Kind kind, const Person& p, Vec2 where) {
  events_.push_back(PersonEvent{kind, p.id, p.agent, where});
}

void Fusion::remove_at(sim::World& world, size_t i, bool despawn) {
  Person& p = people_[i];
  const Vec2 where = world.position(p.agent).value_or(p.position);
  if (despawn && world.alive(p.agent)) (void)world.despawn(p.agent);
  emit(PersonEvent::Kind::Removed, p, where);
  ++stats_.removed;
  unbind_person(p.id);
  people_.erase(people_.begin() + static_cast<std::ptrdiff_t>(i));
  state_.erase(state_.begin() + static_cast<std::ptrdiff_t>(i));
}

void Fusion::rebuild_agent_index() {
  agents_.clear();
  for (const Person& p : people_) agents_[p.agent.packed()] = p.ghost;
}

// A seen person's agent: it moves as its track moved since the last tick (or by the track's
// velocity when the tracks behind it changed), plus a correction towards the track of at most
// max_correction_mps * dt. Consistent tracks are followed exactly; a jump (a ghost coming
// back, a handover between cameras that disagree, a new track id) becomes a slide.
void Fusion::follow(sim::World& world, size_t i, double dt) {
  Person& p = people_[i];
  State& st = state_[i];
  std::vector<Vec2> ps, vs;
  uint32_t mask = 0;
  for (const Obs& o : st.obs) {
    ps.push_back(o.p);
    vs.push_back(o.v);
    if (o.camera < 32) mask |= 1u << o.camera;
  }
  const Vec2 target = mean_p(ps);
  const Vec2 velocity = clamp_length(mean_p(vs), kMaxTrackSpeed);
  const auto h = static_cast<float>(dt);

  std::vector<std::pair<uint32_t, uint32_t>> key;
  for (const Obs& o : st.obs) key.emplace_back(o.camera, o.track);
  const Vec2 agent = world.position(p.agent).value_or(target);
  Vec2 pos;
  if (st.fresh) {
    pos = target;  // just spawned on its track
  } else {
    const bool same_tracks = !p.ghost && key == st.last_key;
    const Vec2 motion =
        same_tracks ? clamp_length(target - p.target, kMaxTrackSpeed * h) : h * velocity;
    const Vec2 predicted = agent + motion;
    pos =
        predicted + clamp_length(target - predicted, std::max(0.0f, desc_.max_correction_mps) * h);
  }
  pos = clamp_into(bounds_, pos);

  if (p.ghost) {
    (void)world.set_kind(p.agent, sim::AgentKind::Tracked);
    p.ghost = false;
    ++stats_.returned;
    emit(PersonEvent::Kind::Returned, p, target);
  }
  if (!world.set_external_state(p.agent, pos, velocity).ok()) ++stats_.rejected;
  p.position = world.position(p.agent).value_or(pos);
  p.velocity = velocity;
  p.target = target;
  p.cameras = static_cast<uint32_t>(st.obs.size());
  p.camera_mask = mask;
  st.last_key = std::move(key);
  st.fresh = false;
}

// An unseen person: becomes a ghost (Virtual, walking on straight at its last speed) and is
// then steered towards a point ghost_horizon_s ahead, refreshed every tick.
void Fusion::ghost_step(sim::World& world, size_t i, double now) {
  Person& p = people_[i];
  State& st = state_[i];
  const std::optional<sim::GroupId> group = world.group_of(p.agent);
  if (!p.ghost) {
    const float speed = length(p.velocity);
    st.ghost_speed = std::min(std::max(speed, desc_.ghost_min_speed), speed_max_);
    st.heading = speed > kStandSpeed ? (1.0f / speed) * p.velocity : Vec2{0, 0};
    (void)world.set_kind(p.agent, sim::AgentKind::Virtual);
    (void)world.set_desired_speed(p.agent, st.ghost_speed);
    if (group && (st.ghost_speed <= kStandSpeed || length(st.heading) == 0.0f)) {
      (void)world.set_group_plan(*group, sim::kNoPlan);  // a stopped person's ghost stands
    }
    p.ghost = true;
    p.ghost_since_s = now;
    p.cameras = 0;
    p.camera_mask = 0;
    st.last_key.clear();
    ++stats_.ghosted;
    emit(PersonEvent::Kind::Ghosted, p, world.position(p.agent).value_or(p.position));
  }
  const Vec2 at = world.position(p.agent).value_or(p.position);
  if (group && st.ghost_speed > kStandSpeed && length(st.heading) > 0.0f) {
    const float ahead = st.ghost_speed * std::max(0.0f, desc_.ghost_horizon_s);
    (void)world.set_group_target(*group, clamp_into(bounds_, at + ahead * st.heading));
  }
  p.position = at;
  p.velocity = world.velocity(p.agent).value_or(Vec2{0, 0});
}

void Fusion::update(sim::World& world, const TickTracks& input) {
  const double now = world.time();
  const double dt = world.scene().sim.dt;

  // 0. People whose agent someone else removed (an operator's DespawnArea) are gone.
  for (size_t i = people_.size(); i-- > 0;) {
    if (!world.alive(people_[i].agent)) remove_at(world, i, false);
  }
  for (State& st : state_) st.obs.clear();

  // 1. This tick's sets, by camera name; the first of duplicate names counts.
  std::map<std::string, const TrackSet*> sets;
  for (const TrackSet& s : input.cameras) sets.emplace(s.camera, &s);

  std::vector<std::pair<Camera*, std::vector<Cand>>> views;
  for (const auto& [name, set] : sets) {
    Camera& cam = camera(name);
    const bool new_set = !cam.seen || set->sequence != cam.sequence;
    if (cam.seen && set->sequence < cam.sequence) cam.bound.clear();  // restarted: ids reused
    cam.seen = true;
    cam.sequence = set->sequence;

    std::vector<Cand> cands;
    const double ahead = std::clamp(std::isfinite(set->age_s) ? set->age_s : 0.0, 0.0,
                                    static_cast<double>(std::max(0.0f, desc_.max_extrapolation_s)));
    for (const TrackObs& t : set->tracks) {
      const Vec2 p{t.x, t.y}, v{t.vx, t.vy};
      if (!finite(t) || !bounds_.contains(p) || length(v) > kMaxTrackSpeed) {
        if (new_set) ++stats_.rejected;  // counted once per set, not once per tick
        continue;
      }
      if (t.state == TrackState::Tentative) continue;
      const auto a = static_cast<float>(ahead);
      cands.push_back(Cand{t.id, t.state, clamp_into(bounds_, p + a * v), v});
    }
    std::stable_sort(cands.begin(), cands.end(),
                     [](const Cand& a, const Cand& b) { return a.track < b.track; });
    const auto dup = std::unique(cands.begin(), cands.end(),
                                 [](const Cand& a, const Cand& b) { return a.track == b.track; });
    if (new_set) stats_.rejected += static_cast<uint64_t>(cands.end() - dup);
    cands.erase(dup, cands.end());
    // A late set holds no observations: its people are ghosts until newer data.
    const bool late = !std::isfinite(set->age_s) || set->age_s > desc_.late_s;
    if (late) cands.clear();
    views.emplace_back(&cam, std::move(cands));
  }

  // The gate within which a person not seen this tick may take a track: grows with the time
  // since it was last seen, as the person may have walked on.
  const auto gate = [&](const Person& p) {
    const double unseen = std::max(0.0, now - p.last_seen_s);
    return desc_.reassociate_m + desc_.reassociate_growth_mps * static_cast<float>(unseen);
  };
  const auto estimate_distance = [&](const Person& p, Vec2 at) {
    const Vec2 agent = world.position(p.agent).value_or(p.position);
    return std::min(length(at - agent), length(at - p.target));
  };

  // 2. Phase A: tracks whose id is bound to a person, in every camera. A confirmed track
  // observes its person; a lost one keeps the binding (it may come back) but observes nothing.
  for (auto& [cam, cands] : views) {
    for (Cand& c : cands) {
      const auto it = cam->bound.find(c.track);
      if (it == cam->bound.end()) continue;
      const size_t i = index_of(it->second);
      if (i >= people_.size()) continue;
      if (c.state != TrackState::Confirmed) {
        c.used = true;
        continue;
      }
      // An id far from where its person can be is another person (a tracker reusing ids).
      const bool seen_before = !people_[i].ghost && people_[i].cameras > 0;
      if (!seen_before && estimate_distance(people_[i], c.p) > gate(people_[i])) {
        cam->bound.erase(it);
        continue;
      }
      state_[i].obs.push_back(Obs{cam->index, c.track, c.p, c.v});
      c.used = true;
    }
  }

  // 3. Phase B, camera by camera: each new confirmed track goes to the nearest person this
  // camera does not see (one to one): a person another camera sees within merge_m and moving
  // alike (the same person in an overlap), or an unseen person or ghost within its gate.
  // Whatever is left is a new person.
  for (auto& [cam, cands] : views) {
    std::vector<Pair> pairs;
    for (uint32_t k = 0; k < cands.size(); ++k) {
      const Cand& c = cands[k];
      if (c.used || c.state != TrackState::Confirmed) continue;
      for (size_t i = 0; i < people_.size(); ++i) {
        const State& st = state_[i];
        const bool seen_here = std::any_of(st.obs.begin(), st.obs.end(),
                                           [&](const Obs& o) { return o.camera == cam->index; });
        if (seen_here) continue;  // two people of one camera are never merged
        if (!st.obs.empty()) {
          std::vector<Vec2> ps, vs;
          for (const Obs& o : st.obs) {
            ps.push_back(o.p);
            vs.push_back(o.v);
          }
          const float d = length(c.p - mean_p(ps));
          if (d <= desc_.merge_m && length(c.v - mean_p(vs)) <= desc_.merge_speed_mps) {
            pairs.push_back(Pair{d, k, people_[i].id, true});
          }
        } else {
          const float d = estimate_distance(people_[i], c.p);
          if (d <= gate(people_[i])) pairs.push_back(Pair{d, k, people_[i].id, false});
        }
      }
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<uint32_t> taken;  // people given a track of this camera in this phase
    for (const Pair& pr : pairs) {
      Cand& c = cands[pr.track_index];
      if (c.used || std::find(taken.begin(), taken.end(), pr.person) != taken.end()) continue;
      const size_t i = index_of(pr.person);
      std::erase_if(cam->bound, [&](const auto& kv) { return kv.second == pr.person; });
      cam->bound[c.track] = pr.person;
      state_[i].obs.push_back(Obs{cam->index, c.track, c.p, c.v});
      c.used = true;
      taken.push_back(pr.person);
      ++(pr.merge ? stats_.merged : stats_.reassociated);
    }
    for (const Cand& c : cands) {
      if (c.used || c.state != TrackState::Confirmed) continue;
      if (people_.size() >= desc_.max_people) {
        ++stats_.rejected;
        continue;
      }
      sim::AgentSpawn spawn;
      spawn.position = c.p;
      spawn.velocity = c.v;
      spawn.kind = sim::AgentKind::Tracked;
      spawn.desired_speed = speed_mean_;  // explicit: no draw from the world's random stream
      auto agent = world.spawn(spawn);
      if (!agent) {
        ++stats_.rejected;
        continue;
      }
      Person p;
      p.id = next_id_++;
      p.agent = *agent;
      p.position = p.target = c.p;
      p.velocity = c.v;
      p.last_seen_s = now;
      State st;
      st.fresh = true;
      st.obs.push_back(Obs{cam->index, c.track, c.p, c.v});
      cam->bound[c.track] = p.id;
      people_.push_back(p);
      state_.push_back(std::move(st));
      ++stats_.appeared;
      emit(PersonEvent::Kind::Appeared, people_.back(), c.p);
    }
  }

  // 4. Every person, in id order: seen ones follow their tracks, unseen ones are ghosts; a
  // ghost unseen for ghost_timeout_s leaves.
  std::vector<size_t> expired;
  for (size_t i = 0; i < people_.size(); ++i) {
    Person& p = people_[i];
    if (!state_[i].obs.empty()) {
      const uint32_t before = p.camera_mask;
      const bool was_seen = !p.ghost && p.cameras > 0;
      follow(world, i, dt);
      if (was_seen && (before & ~p.camera_mask) != 0) ++stats_.handovers;
      p.last_seen_s = now;
    } else {
      ghost_step(world, i, now);
      if (now - p.ghost_since_s >= desc_.ghost_timeout_s) expired.push_back(i);
    }
  }
  for (size_t k = expired.size(); k-- > 0;) remove_at(world, expired[k], true);
  rebuild_agent_index();
}

std::vector<PersonEvent> Fusion::take_events() {
  return std::exchange(events_, {});
}

bool Fusion::is_ghost(sim::AgentId agent) const {
  const auto it = agents_.find(agent.packed());
  return it != agents_.end() && it->second;
}

bool Fusion::is_person(sim::AgentId agent) const {
  return agents_.contains(agent.packed());
}

size_t Fusion::tracked_count() const {
  return static_cast<size_t>(
      std::count_if(people_.begin(), people_.end(), [](const Person& p) { return !p.ghost; }));
}

size_t Fusion::ghost_count() const {
  return people_.size() - tracked_count();
}

void Fusion::clear(sim::World& world) {
  for (const Person& p : people_) {
    const Vec2 where = world.position(p.agent).value_or(p.position);
    if (world.alive(p.agent)) (void)world.despawn(p.agent);
    emit(PersonEvent::Kind::Removed, p, where);
    ++stats_.removed;
  }
  people_.clear();
  state_.clear();
  for (auto& [name, cam] : cameras_) cam.bound.clear();
  agents_.clear();
}

void Fusion::forget() {
  people_.clear();
  state_.clear();
  cameras_.clear();
  camera_names_.clear();
  agents_.clear();
  events_.clear();
}

}  // namespace throng::fusion
