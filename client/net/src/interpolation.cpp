// Snapshot interpolation (Fiedler, "Snapshot Interpolation", gafferongames.com, 2014): render a
// fixed delay behind the newest server time so that there are usually two samples bracketing
// the render time, even when a packet or two is late or lost.
//
// The server → local clock offset is the minimum of (arrival − server time) over arrivals: the
// least-delayed packet is the best estimate of the true offset, as in NTP's clock filter
// (RFC 5905 §10, which keeps the sample with the smallest delay). A pure minimum never moves up
// again, so it would not follow clock drift or a server that skipped ticks; the estimate is
// therefore allowed to rise slowly (kRelaxPerS) and is reset outright after a large jump.

#include "throng/client/interpolation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace throng::client {

namespace {

// How fast the offset may rise towards newer, later arrivals: 10 ms per second of local time.
// Far above any clock drift (ppm), far below the jitter it must not follow.
constexpr double kRelaxPerS = 0.01;
// An arrival this much later than the estimate means the server's clock jumped (a restart, a
// pause, a dropped backlog): start again from it.
constexpr double kResetAfterS = 0.5;

float lerp(float a, float b, float t) {
  return a + (b - a) * t;
}

// Shortest-arc interpolation of two angles in radians; the result is in [0, 2π).
float lerp_angle(float a, float b, float t) {
  constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;
  float d = std::fmod(b - a, kTwoPi);
  if (d > std::numbers::pi_v<float>) d -= kTwoPi;
  if (d < -std::numbers::pi_v<float>) d += kTwoPi;
  float r = std::fmod(a + d * t, kTwoPi);
  if (r < 0) r += kTwoPi;
  return r;
}

}  // namespace

Interpolator::Interpolator(const protocol::Quantization& q, double delay_s,
                           double max_extrapolation_s)
    : q_(q),
      delay_s_(std::max(0.0, delay_s)),
      max_extrapolation_s_(std::max(0.0, max_extrapolation_s)) {}

void Interpolator::insert(Track& track, double time_s, const protocol::AgentState& state) {
  auto& s = track.samples;
  const int n = track.count;
  // Same time again (a duplicated part): the newer copy wins.
  for (int i = 0; i < n; ++i) {
    if (s[i].t == time_s) {
      s[i].s = state;
      return;
    }
  }
  // Insertion point keeping times increasing; parts may arrive out of order.
  int pos = n;
  while (pos > 0 && s[pos - 1].t > time_s) --pos;
  constexpr int kCap = 4;
  if (n == kCap) {
    if (pos == 0) return;  // older than everything kept: useless
    // Drop the oldest to make room.
    for (int i = 1; i < pos; ++i) s[i - 1] = s[i];
    s[pos - 1] = {time_s, state};
    return;
  }
  for (int i = n; i > pos; --i) s[i] = s[i - 1];
  s[pos] = {time_s, state};
  track.count = static_cast<uint8_t>(n + 1);
}

void Interpolator::push(double time_s, std::span<const protocol::AgentState> agents,
                        std::span<const uint32_t> removed_ids) {
  if (!std::isfinite(time_s)) return;
  for (const uint32_t id : removed_ids) agents_.erase(id);
  for (const auto& a : agents) insert(agents_[a.id], time_s, a);
  if (!have_newest_ || time_s > newest_s_) {
    newest_s_ = time_s;
    have_newest_ = true;
  }
  // A full sweep costs O(agents): do it about twice a second of server time, not per part.
  if (newest_s_ - last_sweep_s_ >= kStaleAfterS / 2 || newest_s_ < last_sweep_s_) drop_stale();
}

void Interpolator::drop_stale() {
  last_sweep_s_ = newest_s_;
  const double cutoff = newest_s_ - kStaleAfterS;
  std::erase_if(agents_, [cutoff](const auto& entry) {
    const Track& tr = entry.second;
    return tr.count == 0 || tr.samples[tr.count - 1].t < cutoff;
  });
}

void Interpolator::note_arrival(double server_time_s, double local_now_s) {
  if (!std::isfinite(server_time_s) || !std::isfinite(local_now_s)) return;
  const double candidate = local_now_s - server_time_s;
  if (!have_offset_) {
    offset_s_ = candidate;
    have_offset_ = true;
  } else if (candidate <= offset_s_) {
    offset_s_ = candidate;
  } else if (candidate - offset_s_ > kResetAfterS) {
    offset_s_ = candidate;
  } else {
    const double elapsed = std::max(0.0, local_now_s - last_arrival_local_s_);
    offset_s_ += std::min(candidate - offset_s_, kRelaxPerS * elapsed);
  }
  last_arrival_local_s_ = local_now_s;
}

double Interpolator::render_time_s(double local_now_s) const {
  if (!have_offset_) return newest_s_;  // no clock yet: the newest state, as is
  return local_now_s - offset_s_ - delay_s_;
}

RenderAgent Interpolator::render(const Track& track, double t) const {
  const Sample* s = track.samples;
  const int n = track.count;
  RenderAgent r;
  const auto from = [&](const protocol::AgentState& a) {
    r.id = a.id;
    r.x = q_.x_of(a);
    r.y = q_.y_of(a);
    r.vx = protocol::Quantization::vx_of(a);
    r.vy = protocol::Quantization::vy_of(a);
    r.heading = protocol::Quantization::heading_rad_of(a);
    r.kind = a.kind;
    r.team = a.team;
    r.flags = a.flags;
  };
  if (t <= s[0].t) {  // before everything we hold: no backward extrapolation
    from(s[0].s);
    return r;
  }
  if (t >= s[n - 1].t) {  // late packets: coast on the newest velocity, but not for long
    from(s[n - 1].s);
    const auto dt = static_cast<float>(std::min(t - s[n - 1].t, max_extrapolation_s_));
    r.x = std::clamp(r.x + r.vx * dt, q_.min_x, q_.max_x);
    r.y = std::clamp(r.y + r.vy * dt, q_.min_y, q_.max_y);
    return r;
  }
  int k = 0;
  while (k + 2 < n && s[k + 1].t <= t) ++k;
  const Sample& a = s[k];
  const Sample& b = s[k + 1];
  const auto alpha = static_cast<float>((t - a.t) / (b.t - a.t));
  RenderAgent ra, rb;
  from(a.s);
  ra = r;
  from(b.s);
  rb = r;
  r = alpha < 0.5f ? ra : rb;  // discrete fields from the nearer sample
  r.x = lerp(ra.x, rb.x, alpha);
  r.y = lerp(ra.y, rb.y, alpha);
  r.vx = lerp(ra.vx, rb.vx, alpha);
  r.vy = lerp(ra.vy, rb.vy, alpha);
  r.heading = lerp_angle(ra.heading, rb.heading, alpha);
  return r;
}

void Interpolator::sample(double local_now_s, std::vector<RenderAgent>& out) const {
  out.clear();
  out.reserve(agents_.size());
  const double t = render_time_s(local_now_s);
  for (const auto& [id, track] : agents_) {
    if (track.count > 0) out.push_back(render(track, t));
  }
  std::sort(out.begin(), out.end(),
            [](const RenderAgent& a, const RenderAgent& b) { return a.id < b.id; });
}

void Interpolator::clear() {
  agents_.clear();
  have_offset_ = false;
  offset_s_ = 0;
  have_newest_ = false;
  newest_s_ = 0;
  last_sweep_s_ = 0;
}

}  // namespace throng::client
