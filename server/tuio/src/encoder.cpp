#include "throng/tuio/encoder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "throng/tuio/osc.hpp"

namespace throng::tuio {

namespace {

constexpr std::string_view kCursorAddress = "/tuio/2Dcur";
constexpr std::string_view kObjectAddress = "/tuio/2Dobj";
static_assert(kCursorAddress.size() == kObjectAddress.size());
constexpr size_t kAddressLength = kCursorAddress.size();

// Set message arguments after "set": 2Dcur i f f f f f, 2Dobj i i f f f f f f f f.
constexpr std::string_view kCursorSetTypes = "sifffff";
constexpr std::string_view kObjectSetTypes = "siiffffffff";

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

bool finite(float v) {
  return std::isfinite(v);
}

}  // namespace

sim::Status validate(const EncoderConfig& c) {
  const auto bad = [](std::string m) {
    return sim::Status::error(sim::ErrorCode::InvalidArgument, std::move(m));
  };
  if (c.max_datagram_bytes < kMinDatagramBytes || c.max_datagram_bytes > 65507) {
    return bad("tuio: max datagram bytes " + std::to_string(c.max_datagram_bytes) +
               " is outside 512 … 65507");
  }
  if (!(c.alive_interval_s > 0.0) || !std::isfinite(c.alive_interval_s)) {
    return bad("tuio: the alive interval must be a positive number of seconds");
  }
  const Mapping& m = c.mapping;
  if (!finite(m.offset_x) || !finite(m.offset_y) || !finite(m.scale_x) || !finite(m.scale_y) ||
      m.scale_x == 0.0f || m.scale_y == 0.0f) {
    return bad("tuio: the mapping's offsets and scales must be finite, scales non-zero");
  }
  if (c.host.empty() || c.host.size() > 200 || c.source_prefix.empty() ||
      c.source_prefix.size() > 100) {
    return bad("tuio: source names need a prefix (≤ 100 bytes) and a host (≤ 200 bytes)");
  }
  if (const auto& r = c.objects.region;
      r && !(r->min_x < r->max_x && r->min_y < r->max_y && finite(r->min_x) && finite(r->max_x) &&
             finite(r->min_y) && finite(r->max_y))) {
    return bad("tuio: the object region must have min < max, finite");
  }
  return sim::Status::success();
}

size_t bundle_bytes(Profile profile, size_t source_name_length, size_t alive, size_t sets) {
  const size_t source =
      message_size(kAddressLength, 2, osc_string_size(6) + osc_string_size(source_name_length));
  const size_t alive_msg = message_size(kAddressLength, 1 + alive, osc_string_size(5) + 4 * alive);
  const size_t set = profile == Profile::Cursor
                         ? message_size(kAddressLength, kCursorSetTypes.size(), 4 + 4 * 6)
                         : message_size(kAddressLength, kObjectSetTypes.size(), 4 + 4 * 10);
  const size_t fseq = message_size(kAddressLength, 2, osc_string_size(4) + 4);
  return kBundleHeaderBytes + kBundleElementSizeBytes * (3 + sets) + source + alive_msg +
         sets * set + fseq;
}

size_t source_capacity(Profile profile, size_t source_name_length, size_t max_bytes) {
  size_t n = 0;
  while (bundle_bytes(profile, source_name_length, n + 1, n + 1) <= max_bytes) ++n;
  return n;
}

Encoder::Encoder(const protocol::Quantization& q, EncoderConfig config)
    : q_(q), config_(std::move(config)) {
  width_m_ = q_.max_x - q_.min_x;
  height_m_ = q_.max_y - q_.min_y;
  if (!(width_m_ > 0.0f)) width_m_ = 1.0f;
  if (!(height_m_ > 0.0f)) height_m_ = 1.0f;
  (void)source_with_room(Profile::Cursor);  // source 0 is always the people's
}

std::pair<float, float> Encoder::normalise(float x_m, float y_m) const {
  const Mapping& m = config_.mapping;
  float u = (x_m - q_.min_x) / width_m_;
  float v = (y_m - q_.min_y) / height_m_;
  if (m.flip_y) v = 1.0f - v;
  u = m.offset_x + m.scale_x * u;
  v = m.offset_y + m.scale_y * v;
  if (m.clamp) {
    u = std::clamp(u, 0.0f, 1.0f);
    v = std::clamp(v, 0.0f, 1.0f);
  }
  return {u, v};
}

uint32_t Encoder::source_with_room(Profile profile) {
  for (size_t i = 0; i < sources_.size(); ++i) {
    const Source& s = sources_[i];
    if (s.profile == profile && s.alive.size() < s.capacity) return static_cast<uint32_t>(i);
  }
  Source s;
  s.profile = profile;
  s.name = config_.source_prefix + "-" + std::to_string(sources_.size()) + "@" + config_.host;
  s.capacity =
      std::max<size_t>(1, source_capacity(profile, s.name.size(), config_.max_datagram_bytes));
  s.dirty = true;
  sources_.push_back(std::move(s));
  return static_cast<uint32_t>(sources_.size() - 1);
}

bool Encoder::passes(const protocol::AgentState& a) const {
  const ObjectFilter& f = config_.objects;
  if (a.kind != static_cast<uint8_t>(protocol::WireKind::Virtual)) return false;
  if ((a.flags & protocol::kFlagGhost) != 0) return false;  // a person (the bridge marks it)
  const bool leader = (a.flags & protocol::kFlagLeader) != 0;
  if (leader ? !f.leaders : !f.followers) return false;
  if (!f.teams.empty() && std::find(f.teams.begin(), f.teams.end(), a.team) == f.teams.end()) {
    return false;
  }
  if (f.region && !f.region->contains(q_.x_of(a), q_.y_of(a))) return false;
  return true;
}

Encoder::Values Encoder::values(const protocol::AgentState& a, Track& t, double time_s) const {
  const Mapping& m = config_.mapping;
  Values v{};
  std::tie(v.x, v.y) = normalise(q_.x_of(a), q_.y_of(a));
  v.vx = protocol::Quantization::vx_of(a) / width_m_ * m.scale_x;
  v.vy = protocol::Quantization::vy_of(a) / height_m_ * m.scale_y * (m.flip_y ? -1.0f : 1.0f);
  // TUIO's angle is the direction in its own frame: mirrored with y.
  const float heading = protocol::Quantization::heading_rad_of(a);
  float angle = m.flip_y ? kTwoPi - heading : heading;
  if (angle >= kTwoPi) angle -= kTwoPi;
  v.angle = angle;
  const float speed = std::hypot(v.vx, v.vy);
  const float turns = angle / kTwoPi;
  const auto dt = static_cast<float>(time_s - t.time_s);
  if (t.ever_sent && dt > 0.0f) {
    float dturns = turns - t.turns;
    dturns -= std::round(dturns);  // the short way round
    v.turn_speed = dturns / dt;
    v.accel = (speed - t.speed) / dt;
    v.turn_accel = (v.turn_speed - t.turn_speed) / dt;
  }
  if (dt > 0.0f || !t.ever_sent) {
    t.speed = speed;
    t.turns = turns;
    t.turn_speed = v.turn_speed;
    t.time_s = time_s;
  }
  return v;
}

void Encoder::place(const protocol::AgentState& a, Profile profile, int32_t cls, double time_s) {
  const int32_t sid = session_id(a.id);
  auto [it, inserted] = tracks_.try_emplace(a.id);
  Track& t = it->second;
  if (!inserted && t.profile != profile) {  // a person became a virtual agent, or back
    Source& old = sources_[t.source];
    if (const auto pos = std::find(old.alive.begin(), old.alive.end(), sid);
        pos != old.alive.end()) {
      old.alive.erase(pos);
    }
    old.dirty = true;
    t = Track{};
    inserted = true;
  }
  if (inserted) {
    t.profile = profile;
    t.source = source_with_room(profile);
    sources_[t.source].alive.push_back(sid);
    sources_[t.source].dirty = true;
  }
  t.seen = frame_;
  const bool changed =
      !t.ever_sent || a.x != t.sent.x || a.y != t.sent.y || a.vx != t.sent.vx ||
      a.vy != t.sent.vy ||
      (profile == Profile::Object && (a.heading != t.sent.heading || cls != t.class_id));
  // Derivatives need every frame's state, sent or not; the first frame sets them.
  const Values v = values(a, t, time_s);
  if (!changed) return;
  Source& s = sources_[t.source];
  s.pending.push_back(Pending{sid, cls, v});
  t.sent = a;
  t.class_id = cls;
  t.ever_sent = true;
}

FrameStats Encoder::encode(const protocol::View& view, double time_s,
                           std::vector<std::vector<uint8_t>>& out) {
  ++frame_;
  for (Source& s : sources_) s.pending.clear();
  FrameStats stats;
  const auto& agents = view.agents;
  for (uint32_t i = 0; i < agents.size(); ++i) {
    const protocol::AgentState& a = agents[i];
    if (a.kind == static_cast<uint8_t>(protocol::WireKind::Tracked) ||
        a.kind == static_cast<uint8_t>(protocol::WireKind::Remote)) {
      place(a, Profile::Cursor, 0, time_s);
      ++stats.cursors;
    }
  }
  const size_t max_objects = config_.objects.max_agents;
  size_t objects = 0;
  if (max_objects > 0) {
    const auto cls_of = [](const protocol::AgentState& a) {
      return class_id(a.team, (a.flags & protocol::kFlagLeader) != 0 ? ObjectKind::Leader
                                                                     : ObjectKind::Follower);
    };
    // Those already sent keep their place, then new ones in id order while there is room.
    for (uint32_t i = 0; i < agents.size() && objects < max_objects; ++i) {
      const auto t = tracks_.find(agents[i].id);
      if (t == tracks_.end() || t->second.profile != Profile::Object || !passes(agents[i])) {
        continue;
      }
      place(agents[i], Profile::Object, cls_of(agents[i]), time_s);
      ++objects;
    }
    for (uint32_t i = 0; i < agents.size() && objects < max_objects; ++i) {
      const auto t = tracks_.find(agents[i].id);
      if (t != tracks_.end() && t->second.seen == frame_) continue;
      if (!passes(agents[i])) continue;
      place(agents[i], Profile::Object, cls_of(agents[i]), time_s);
      ++objects;
    }
  }
  stats.objects = objects;
  // Gone (or filtered out): off their source's alive list.
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (it->second.seen == frame_) {
      ++it;
      continue;
    }
    Source& s = sources_[it->second.source];
    const int32_t sid = session_id(it->first);
    if (const auto pos = std::find(s.alive.begin(), s.alive.end(), sid); pos != s.alive.end()) {
      s.alive.erase(pos);
    }
    s.dirty = true;
    it = tracks_.erase(it);
  }

  bool any = false;
  for (Source& s : sources_) {
    s.due = s.dirty || !s.pending.empty() || time_s - s.last_sent_s >= config_.alive_interval_s;
    any = any || s.due;
  }
  stats.sources = sources_.size();
  if (!any) return stats;
  ++fseq_;
  for (Source& s : sources_) {
    if (!s.due) continue;
    out.emplace_back();
    std::vector<uint8_t>& bytes = out.back();
    bytes.reserve(bundle_bytes(s.profile, s.name.size(), s.alive.size(), s.pending.size()));
    write_bundle(s, bytes);
    s.last_sent_s = time_s;
    s.dirty = false;
    ++stats.datagrams;
    stats.bytes += bytes.size();
    stats.largest = std::max(stats.largest, bytes.size());
    stats.sets += s.pending.size();
  }
  return stats;
}

void Encoder::write_bundle(const Source& s, std::vector<uint8_t>& out) {
  const std::string_view address = s.profile == Profile::Cursor ? kCursorAddress : kObjectAddress;
  Writer w(out);
  w.begin_bundle();
  w.begin(address, "ss");
  w.add_string("source");
  w.add_string(s.name);
  types_.assign(1, 's');
  types_.append(s.alive.size(), 'i');
  w.begin(address, types_);
  w.add_string("alive");
  for (const int32_t id : s.alive) w.add_int(id);
  for (const Pending& p : s.pending) {
    const Values& v = p.values;
    if (s.profile == Profile::Cursor) {
      w.begin(address, kCursorSetTypes);
      w.add_string("set");
      w.add_int(p.id);
      w.add_float(v.x);
      w.add_float(v.y);
      w.add_float(v.vx);
      w.add_float(v.vy);
      w.add_float(v.accel);
    } else {
      w.begin(address, kObjectSetTypes);
      w.add_string("set");
      w.add_int(p.id);
      w.add_int(p.class_id);
      w.add_float(v.x);
      w.add_float(v.y);
      w.add_float(v.angle);
      w.add_float(v.vx);
      w.add_float(v.vy);
      w.add_float(v.turn_speed);
      w.add_float(v.accel);
      w.add_float(v.turn_accel);
    }
  }
  w.begin(address, "si");
  w.add_string("fseq");
  w.add_int(fseq_);
  w.finish();
}

std::vector<uint8_t> encode_event(const ShowEvent& e, const Encoder& mapping) {
  std::vector<uint8_t> out;
  Writer w(out);
  switch (e.kind) {
    case ShowEvent::Kind::TrackEnter: {
      const auto [x, y] = mapping.normalise(e.x_m, e.y_m);
      w.begin("/throng/track/enter", "iff");
      w.add_int(e.id);
      w.add_float(x);
      w.add_float(y);
      break;
    }
    case ShowEvent::Kind::TrackLeave:
      w.begin("/throng/track/leave", "i");
      w.add_int(e.id);
      break;
    case ShowEvent::Kind::Score:
      w.begin("/throng/score", "ii");
      w.add_int(e.id);
      w.add_int(e.value);
      break;
    case ShowEvent::Kind::Mode:
      w.begin("/throng/mode", "s");
      w.add_string(e.text);
      break;
  }
  w.finish();
  return out;
}

}  // namespace throng::tuio
