// The synthetic camera's people: who they look like, where they walk, when they stop.

#include <algorithm>
#include <cmath>

#include "synthetic_internal.hpp"

namespace throng::vision::synth {
namespace {

constexpr double kMargin = 1.0;  // metres of scene around the view: people walk in from there

struct Weighted {
  double w;
  cv::Vec3f bgr;
};

cv::Vec3f pick(Rng& rng, const Weighted* table, int n) {
  double total = 0;
  for (int i = 0; i < n; ++i) total += table[i].w;
  double x = rng.uniform() * total;
  for (int i = 0; i < n; ++i) {
    if (x < table[i].w) return table[i].bgr;
    x -= table[i].w;
  }
  return table[n - 1].bgr;
}

cv::Vec3f jitter(Rng& rng, const cv::Vec3f& c, double amount) {
  const double g = 1 + amount * (rng.uniform() * 2 - 1);
  cv::Vec3f out;
  for (int k = 0; k < 3; ++k)
    out[k] = static_cast<float>(
        std::clamp(c[k] * g * (1 + 0.3 * amount * (rng.uniform() * 2 - 1)), 5.0, 250.0));
  return out;
}

const Weighted kHair[] = {
    {35, {18, 18, 22}},   {25, {25, 35, 55}}, {15, {40, 62, 95}},   {9, {95, 150, 195}},
    {8, {140, 142, 145}}, {5, {30, 50, 125}}, {3, {205, 205, 208}},
};
const Weighted kClothes[] = {
    {14, {25, 25, 28}},   {8, {225, 228, 230}}, {10, {80, 40, 25}},   {10, {110, 110, 112}},
    {6, {40, 40, 180}},   {7, {170, 100, 40}},  {5, {60, 120, 50}},   {4, {40, 190, 220}},
    {6, {140, 175, 200}}, {5, {40, 70, 110}},   {3, {160, 130, 220}}, {3, {30, 120, 230}},
    {4, {60, 60, 70}},    {4, {120, 150, 160}}, {3, {130, 60, 110}},
};
const Weighted kTrousers[] = {
    {30, {110, 72, 42}},   {20, {70, 45, 30}}, {20, {28, 28, 30}},
    {10, {110, 150, 170}}, {10, {95, 95, 98}}, {5, {150, 175, 195}},
};
const Weighted kShoes[] = {
    {50, {30, 30, 32}},
    {25, {215, 218, 220}},
    {15, {40, 60, 90}},
    {10, {150, 90, 50}},
};

cv::Point2d rotate(const cv::Point2d& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x - s * v.y, s * v.x + c * v.y};
}

bool outside(const cv::Vec4d& r, const cv::Point2d& p, double grow) {
  return p.x < r[0] - grow || p.x > r[2] + grow || p.y < r[1] - grow || p.y > r[3] + grow;
}

}  // namespace

World::World(const SyntheticConfig& config, const Camera& cam)
    : cfg_(config), view_(cam.floor_view()), rng_(config.seed, 3) {
  scene_ = {view_[0] - kMargin, view_[1] - kMargin, view_[2] + kMargin, view_[3] + kMargin};
  // Split the population into groups (alone, or 2-3 side by side).
  int assigned = 0;
  while (assigned < cfg_.people) {
    int size = 1;
    const int left = cfg_.people - assigned;
    if (left >= 2 && rng_.chance(cfg_.groups)) size = std::min(left, rng_.chance(0.6) ? 2 : 3);
    Group g;
    for (int k = 0; k < size; ++k) {
      g.members.push_back(static_cast<int>(people_.size()));
      Person p;
      p.group = static_cast<int>(groups_.size());
      people_.push_back(p);
      formation_.emplace_back();
    }
    groups_.push_back(g);
    assigned += size;
  }
  const bool start_inside = cfg_.empty_s <= 0;
  for (Group& g : groups_) {
    if (start_inside) {
      spawn(g, true);
    } else {
      g.active = false;
      g.respawn_at = cfg_.empty_s + rng_.uniform(0, 6);
    }
  }
}

Appearance random_appearance(Rng& rng) {
  Appearance a;
  a.height = std::clamp(1.72 + 0.09 * rng.gauss(), 1.55, 1.95);
  a.shoulder =
      std::clamp(0.38 + (a.height - 1.55) / 0.4 * 0.09 + rng.uniform(-0.02, 0.05), 0.38, 0.52);
  a.hip = a.shoulder * rng.uniform(0.72, 0.85);
  a.depth = rng.uniform(0.21, 0.28);
  a.head_len = rng.uniform(0.185, 0.21);
  a.head_wid = rng.uniform(0.145, 0.165);
  const double tone = rng.uniform();
  const cv::Vec3f dark(45, 62, 100), light(165, 190, 232);
  a.skin = jitter(rng, dark + (light - dark) * static_cast<float>(tone), 0.05);
  a.hair = jitter(rng, pick(rng, kHair, std::size(kHair)), 0.12);
  a.bald = rng.chance(0.05);
  const double hat = rng.uniform();
  a.hat = hat < 0.08 ? 1 : (hat < 0.15 ? 2 : 0);
  a.long_hair = rng.chance(0.25);
  a.short_sleeves = rng.chance(0.3);
  a.backpack = rng.chance(0.2);
  const double pat = rng.uniform();
  a.pattern = pat < 0.7 ? 0 : (pat < 0.88 ? 1 : 2);
  a.stripes = static_cast<float>(rng.uniform(5, 12));
  a.shirt = jitter(rng, pick(rng, kClothes, std::size(kClothes)), 0.15);
  a.shirt2 = jitter(rng, pick(rng, kClothes, std::size(kClothes)), 0.15);
  a.trousers = jitter(rng, pick(rng, kTrousers, std::size(kTrousers)), 0.12);
  a.shoes = jitter(rng, pick(rng, kShoes, std::size(kShoes)), 0.1);
  a.extra = jitter(rng, pick(rng, kClothes, std::size(kClothes)), 0.15);
  return a;
}

Appearance World::random_look() {
  return random_appearance(rng_);
}

// A new group (new ids, new looks) on a straight path between two edges of the scene; with
// `inside`, already some way along it (the first frame of a stream that starts full).
void World::spawn(Group& g, bool inside) {
  const auto edge_point = [&](int edge, double s) {
    const double x0 = scene_[0], y0 = scene_[1], x1 = scene_[2], y1 = scene_[3];
    switch (edge) {
      case 0:
        return cv::Point2d(x0, y0 + s * (y1 - y0));
      case 1:
        return cv::Point2d(x1, y0 + s * (y1 - y0));
      case 2:
        return cv::Point2d(x0 + s * (x1 - x0), y0);
      default:
        return cv::Point2d(x0 + s * (x1 - x0), y1);
    }
  };
  const int size = static_cast<int>(g.members.size());
  for (int attempt = 0; attempt < 30; ++attempt) {
    const int e_in = rng_.below(4);
    const int opposite = e_in ^ 1;
    const int e_out = rng_.chance(0.7) ? opposite : ((e_in < 2 ? 2 : 0) + rng_.below(2));
    g.start = edge_point(e_in, rng_.uniform(0.1, 0.9));
    const cv::Point2d goal = edge_point(e_out, rng_.uniform(0.1, 0.9));
    const cv::Point2d delta = goal - g.start;
    g.length = std::hypot(delta.x, delta.y);
    if (g.length < 2) continue;
    g.dir = delta / g.length;
    const cv::Point2d mid = g.start + delta * 0.5;
    if (outside(view_, mid, -0.3)) continue;  // the path should cross the view
    break;
  }
  g.speed = std::clamp(
      cfg_.speed * (1 + std::clamp(0.15 * rng_.gauss(), -0.35, 0.35)) * (size > 1 ? 0.9 : 1.0), 0.3,
      3.0);
  g.wobble = 0;
  g.speed_factor = 1;
  g.stop_state = 0;
  if (rng_.chance(cfg_.standstill)) {
    g.stop_state = 1;
    g.stop_at = g.length * rng_.uniform(0.35, 0.65);
    g.stop_left = rng_.uniform(cfg_.stop_min_s, cfg_.stop_max_s);
  }
  // Formation: side by side across the walking direction, a little ragged.
  std::vector<cv::Point2d> offsets;
  if (size == 2) offsets = {{0, -0.32}, {0, 0.32}};
  if (size == 3) offsets = {{0, -0.62}, {0, 0}, {0, 0.62}};
  if (size == 1) offsets = {{0, 0}};
  for (int k = 0; k < size; ++k) {
    offsets[k].x += size > 1 ? rng_.uniform(-0.12, 0.12) : 0;
    offsets[k].y += size > 1 ? rng_.uniform(-0.05, 0.05) : 0;
  }
  double progress = 0;
  for (int attempt = 0; attempt < (inside ? 30 : 1); ++attempt) {
    progress = inside ? rng_.uniform(0.05, 0.95) * g.length : 0;
    const cv::Point2d anchor = g.start + g.dir * progress;
    const cv::Point2d left(-g.dir.y, g.dir.x);
    bool clear = true;
    for (size_t i = 0; i < people_.size() && inside; ++i) {
      if (!groups_[people_[i].group].active) continue;
      for (int k = 0; k < size; ++k) {
        const cv::Point2d q = anchor + g.dir * offsets[k].x + left * offsets[k].y;
        const cv::Point2d dq = people_[i].pos - q;
        if (std::hypot(dq.x, dq.y) < 0.8) clear = false;
      }
    }
    if (clear) break;
  }
  if (g.stop_state == 1 && progress > g.stop_at) g.stop_state = 0;
  g.anchor = g.start + g.dir * progress;
  g.anchor_heading = std::atan2(g.dir.y, g.dir.x);
  const cv::Point2d left(-g.dir.y, g.dir.x);
  for (int k = 0; k < size; ++k) {
    const int i = g.members[k];
    Person& p = people_[i];
    formation_[i] = offsets[k];
    p.id = next_id_++;
    p.look = random_look();
    p.pos = g.anchor + g.dir * offsets[k].x + left * offsets[k].y;
    p.vel = g.dir * g.speed;
    p.speed = g.speed;
    p.heading = g.anchor_heading;
    p.phase = rng_.uniform(0, 2 * M_PI);
  }
  g.active = true;
}

void World::step(double t, double dt) {
  // Anchors.
  for (Group& g : groups_) {
    if (!g.active) continue;
    const double progress = (g.anchor - g.start).dot(g.dir);
    if (g.stop_state == 1 && progress >= g.stop_at) g.stop_state = 2;
    if (g.stop_state == 2) {
      g.speed_factor = std::max(0.0, g.speed_factor - dt / 0.6);
      if (g.speed_factor == 0) {
        g.stop_left -= dt;
        if (g.stop_left <= 0) g.stop_state = 0;
      }
    } else {
      g.speed_factor = std::min(1.0, g.speed_factor + dt / 0.8);
    }
    g.wobble += -g.wobble * dt / 3 + 0.12 * std::sqrt(dt) * rng_.gauss();
    g.wobble = std::clamp(g.wobble, -0.35, 0.35);
    // Keep heading back towards the path's line so the group ends where it meant to.
    const cv::Point2d left(-g.dir.y, g.dir.x);
    const double off_line = (g.anchor - g.start).dot(left);
    const double heading_off = std::clamp(g.wobble - 0.3 * off_line, -0.5, 0.5);
    const cv::Point2d h = rotate(g.dir, heading_off);
    g.anchor += h * (g.speed * g.speed_factor * dt);
    g.anchor_heading = std::atan2(h.y, h.x);
  }
  // People: follow the formation slot, keep apart, turn towards where they walk.
  const size_t n = people_.size();
  for (size_t i = 0; i < n; ++i) {
    Person& p = people_[i];
    const Group& g = groups_[p.group];
    if (!g.active) continue;
    const cv::Point2d fwd(std::cos(g.anchor_heading), std::sin(g.anchor_heading));
    const cv::Point2d left(-fwd.y, fwd.x);
    const cv::Point2d target = g.anchor + fwd * formation_[i].x + left * formation_[i].y;
    cv::Point2d want = fwd * (g.speed * g.speed_factor) + (target - p.pos) * 1.5;
    for (size_t j = 0; j < n; ++j) {
      if (j == i || !groups_[people_[j].group].active) continue;
      const cv::Point2d dv = p.pos - people_[j].pos;
      const double d = std::hypot(dv.x, dv.y);
      const double range = people_[j].group == p.group ? 0.45 : 0.75;
      if (d >= range) continue;
      const cv::Point2d away = d > 1e-6 ? dv / d : cv::Point2d(i < j ? 1 : -1, 0);
      const double push = 1.8 * (range - d) / range;
      want += away * push + cv::Point2d(away.y, -away.x) * (0.3 * push);
    }
    const double cap = std::max(0.4, 1.6 * g.speed);
    const double wn = std::hypot(want.x, want.y);
    if (wn > cap) want *= cap / wn;
    p.vel += (want - p.vel) * std::min(1.0, dt / 0.35);
    p.pos += p.vel * dt;
    p.speed = std::hypot(p.vel.x, p.vel.y);
    if (p.speed > 0.15) {
      double diff = std::atan2(p.vel.y, p.vel.x) - p.heading;
      diff = std::remainder(diff, 2 * M_PI);
      p.heading += std::clamp(diff, -4 * dt, 4 * dt);
    } else if (g.stop_state == 2) {
      // Standing people are not statues: they turn a little now and then.
      p.heading += 0.25 * std::sqrt(dt) * rng_.gauss();
    }
    p.phase =
        std::fmod(p.phase + 2 * M_PI * p.speed / (1.35 * p.look.height / 1.75) * dt, 2 * M_PI);
  }
  // Leaving and entering.
  for (Group& g : groups_) {
    if (g.active) {
      const double progress = (g.anchor - g.start).dot(g.dir);
      bool gone = progress > 0.5 * g.length;
      for (int i : g.members) gone = gone && outside(view_, people_[i].pos, 0.5);
      if (gone || progress > g.length + 3) {
        g.active = false;
        g.respawn_at = t + rng_.uniform(0.3, 2.0);
      }
    } else if (t >= g.respawn_at) {
      spawn(g, false);
    }
  }
}

}  // namespace throng::vision::synth
