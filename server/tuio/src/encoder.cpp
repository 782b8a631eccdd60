#include "throng/tuio/encoder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "throng/tuio/osc.hpp"

namespace throng::tuio {

namespace {

constexpr std::string_view kCursorAddress = "/tuio/2Dcur";
constexpr std::string_view kObjectAddress = "/tuio/2Dobj";
constexpr std::string_view kBlobAddress = "/tuio/2Dblb";
static_assert(kCursorAddress.size() == kObjectAddress.size());
static_assert(kCursorAddress.size() == kBlobAddress.size());
constexpr size_t kAddressLength = kCursorAddress.size();

// Set message arguments after "set": 2Dcur i f f f f f, 2Dobj i i f f f f f f f f,
// 2Dblb i f f f f f f f f f f f (x y a w h f X Y A m r).
constexpr std::string_view kCursorSetTypes = "sifffff";
constexpr std::string_view kObjectSetTypes = "siiffffffff";
constexpr std::string_view kBlobSetTypes = "sifffffffffff";

// TUIO 2.0 (tuio.org/?tuio20): every address is 10 characters.
constexpr std::string_view kFrameAddress = "/tuio2/frm";
constexpr std::string_view kPointerAddress = "/tuio2/ptr";
constexpr std::string_view kTokenAddress = "/tuio2/tok";
constexpr std::string_view kBoundsAddress = "/tuio2/bnd";
constexpr std::string_view kAliveAddress = "/tuio2/alv";
constexpr size_t kAddress2Length = kFrameAddress.size();
constexpr std::string_view kFrameTypes = "itis";  // f_id, time, dim, source
// s_id tu_id c_id x y angle shear radius press, then X Y P(ressure speed) m p(ressure accel).
constexpr std::string_view kPointerTypes = "iiifffffffffff";
// s_id tu_id c_id x y angle, then X Y A m r.
constexpr std::string_view kTokenTypes = "iiiffffffff";
// s_id x y angle width height area, then X Y A m r.
constexpr std::string_view kBoundsTypes = "ifffffffffff";
static_assert(kPointerTypes.size() == 14 && kTokenTypes.size() == 11 && kBoundsTypes.size() == 12);

constexpr double kNtpUnixOffsetS = 2208988800.0;  // 1900-01-01 to 1970-01-01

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
  if (c.version != 1 && c.version != 2) return bad("tuio: the version must be 1 or 2");
  if (!(c.person_radius_m > 0.0f) || !(c.agent_radius_m > 0.0f) || !finite(c.person_radius_m) ||
      !finite(c.agent_radius_m) || !std::isfinite(c.unix_origin_s)) {
    return bad("tuio: body radii must be positive and finite");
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

size_t bundle_bytes(Profile profile, size_t source_name_length, size_t alive, size_t sets,
                    int version) {
  if (version == 2) {
    const size_t frame = message_size(kAddress2Length, kFrameTypes.size(),
                                      4 + 8 + 4 + osc_string_size(source_name_length));
    const size_t alive_msg = message_size(kAddress2Length, alive, 4 * alive);
    const size_t component =
        profile == Profile::Object
            ? message_size(kAddress2Length, kTokenTypes.size(), 4 * kTokenTypes.size())
            : message_size(kAddress2Length, kPointerTypes.size(), 4 * kPointerTypes.size());
    const size_t bounds =
        message_size(kAddress2Length, kBoundsTypes.size(), 4 * kBoundsTypes.size());
    return kBundleHeaderBytes + kBundleElementSizeBytes * (2 + 2 * sets) + frame + alive_msg +
           sets * (component + bounds);
  }
  const size_t source =
      message_size(kAddressLength, 2, osc_string_size(6) + osc_string_size(source_name_length));
  const size_t alive_msg = message_size(kAddressLength, 1 + alive, osc_string_size(5) + 4 * alive);
  const size_t set = profile == Profile::Cursor
                         ? message_size(kAddressLength, kCursorSetTypes.size(), 4 + 4 * 6)
                     : profile == Profile::Object
                         ? message_size(kAddressLength, kObjectSetTypes.size(), 4 + 4 * 10)
                         : message_size(kAddressLength, kBlobSetTypes.size(), 4 + 4 * 12);
  const size_t fseq = message_size(kAddressLength, 2, osc_string_size(4) + 4);
  return kBundleHeaderBytes + kBundleElementSizeBytes * (3 + sets) + source + alive_msg +
         sets * set + fseq;
}

size_t source_capacity(Profile profile, size_t source_name_length, size_t max_bytes, int version) {
  size_t n = 0;
  while (bundle_bytes(profile, source_name_length, n + 1, n + 1, version) <= max_bytes) ++n;
  return n;
}

uint64_t ntp_time_tag(double unix_s) {
  const double ntp = std::max(0.0, unix_s + kNtpUnixOffsetS);
  const double seconds = std::floor(ntp);
  const auto fraction = static_cast<uint64_t>((ntp - seconds) * 4294967296.0);
  return (static_cast<uint64_t>(seconds) << 32) | std::min<uint64_t>(fraction, 0xffffffffu);
}

Encoder::Encoder(const protocol::Quantization& q, EncoderConfig config)
    : q_(q), config_(std::move(config)) {
  width_m_ = q_.max_x - q_.min_x;
  height_m_ = q_.max_y - q_.min_y;
  if (!(width_m_ > 0.0f)) width_m_ = 1.0f;
  if (!(height_m_ > 0.0f)) height_m_ = 1.0f;
  // Source 0 is always the people's.
  (void)source_with_room(config_.version == 1 && config_.people_as_blobs ? Profile::Blob
                                                                         : Profile::Cursor);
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
  // TUIO 2.0 names a source "name:instance@address"; 1.1 has no rule, "name-N@address" reads.
  s.name = config_.source_prefix + (config_.version == 2 ? ":" : "-") +
           std::to_string(sources_.size()) + "@" + config_.host;
  s.capacity = std::max<size_t>(
      1, source_capacity(profile, s.name.size(), config_.max_datagram_bytes, config_.version));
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

std::pair<float, float> Encoder::size_of(float radius_m) const {
  const Mapping& m = config_.mapping;
  return {std::fabs(2.0f * radius_m / width_m_ * m.scale_x),
          std::fabs(2.0f * radius_m / height_m_ * m.scale_y)};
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
      ((profile != Profile::Cursor || config_.version == 2) && a.heading != t.sent.heading) ||
      cls != t.class_id || a.team != t.sent.team;
  // Derivatives need every frame's state, sent or not; the first frame sets them.
  const Values v = values(a, t, time_s);
  Source& s = sources_[t.source];
  if (!changed && !s.full) return;
  s.pending.push_back(Pending{sid, cls, a.team, v});
  t.sent = a;
  t.class_id = cls;
  t.ever_sent = true;
}

FrameStats Encoder::encode(const protocol::View& view, double time_s,
                           std::vector<std::vector<uint8_t>>& out) {
  ++frame_;
  // A reference TUIO client creates a cursor or object on its first set, not from alive: the
  // resend and a source whose last datagram did not go out carry every live id in set, so a
  // receiver that starts late or lost a datagram sees agents that stand still.
  for (Source& s : sources_) {
    s.pending.clear();
    s.full = s.resend_next || time_s - s.last_sent_s >= config_.alive_interval_s;
    s.resend_next = false;
  }
  FrameStats stats;
  const auto& agents = view.agents;
  const Profile people =
      config_.version == 1 && config_.people_as_blobs ? Profile::Blob : Profile::Cursor;
  for (uint32_t i = 0; i < agents.size(); ++i) {
    const protocol::AgentState& a = agents[i];
    if (a.kind == static_cast<uint8_t>(protocol::WireKind::Tracked) ||
        a.kind == static_cast<uint8_t>(protocol::WireKind::Remote)) {
      place(a, people, 0, time_s);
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
    s.due = s.dirty || !s.pending.empty() || s.full;
    any = any || s.due;
  }
  stats.sources = sources_.size();
  datagram_sources_.clear();
  if (!any) return stats;
  fseq_ = next_fseq(fseq_);
  for (uint32_t i = 0; i < sources_.size(); ++i) {
    Source& s = sources_[i];
    if (!s.due) continue;
    datagram_sources_.push_back(i);
    out.emplace_back();
    std::vector<uint8_t>& bytes = out.back();
    bytes.reserve(
        bundle_bytes(s.profile, s.name.size(), s.alive.size(), s.pending.size(), config_.version));
    if (config_.version == 2) {
      write_bundle_v2(s, time_s, bytes);
    } else {
      write_bundle(s, bytes);
    }
    s.last_sent_s = time_s;
    s.dirty = false;
    ++stats.datagrams;
    stats.bytes += bytes.size();
    stats.largest = std::max(stats.largest, bytes.size());
    stats.sets += s.pending.size();
  }
  return stats;
}

void Encoder::resend(size_t datagram) {
  if (datagram >= datagram_sources_.size()) return;
  Source& s = sources_[datagram_sources_[datagram]];
  s.resend_next = true;
  s.dirty = true;  // an alive change it carried is lost too
}

void Encoder::add_object_motion(Writer& w, const Values& v) {
  w.add_float(v.x);
  w.add_float(v.y);
  w.add_float(v.angle);
  w.add_float(v.vx);
  w.add_float(v.vy);
  w.add_float(v.turn_speed);
  w.add_float(v.accel);
  w.add_float(v.turn_accel);
}

void Encoder::add_bounds(Writer& w, const Values& v, float width, float height, float area) {
  w.add_float(v.x);
  w.add_float(v.y);
  w.add_float(v.angle);
  w.add_float(width);
  w.add_float(height);
  w.add_float(area);
  w.add_float(v.vx);
  w.add_float(v.vy);
  w.add_float(v.turn_speed);
  w.add_float(v.accel);
  w.add_float(v.turn_accel);
}

void Encoder::write_bundle(const Source& s, std::vector<uint8_t>& out) {
  const std::string_view address = s.profile == Profile::Cursor   ? kCursorAddress
                                   : s.profile == Profile::Object ? kObjectAddress
                                                                  : kBlobAddress;
  const auto [width, height] = size_of(config_.person_radius_m);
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
    } else if (s.profile == Profile::Blob) {
      w.begin(address, kBlobSetTypes);
      w.add_string("set");
      w.add_int(p.id);
      // TUIO 1.1's f: the blob's area, in the same normalised units (an ellipse).
      add_bounds(w, v, width, height, std::numbers::pi_v<float> / 4.0f * width * height);
    } else {
      w.begin(address, kObjectSetTypes);
      w.add_string("set");
      w.add_int(p.id);
      w.add_int(p.class_id);
      add_object_motion(w, v);
    }
  }
  w.begin(address, "si");
  w.add_string("fseq");
  w.add_int(fseq_);
  w.finish();
}

void Encoder::write_bundle_v2(const Source& s, double time_s, std::vector<uint8_t>& out) {
  Writer w(out);
  w.begin_bundle();
  w.begin(kFrameAddress, kFrameTypes);
  w.add_int(fseq_);
  w.add_time_tag(ntp_time_tag(config_.unix_origin_s + time_s));
  // dim: the "sensor" in its own units, width << 16 | height: here the floor in centimetres
  // (the positions' resolution), each clamped to 16 bits.
  const auto cm = [](float m) {
    return static_cast<uint32_t>(std::clamp(std::round(m * 100.0f), 1.0f, 65535.0f));
  };
  w.add_int(static_cast<int32_t>((cm(width_m_) << 16) | cm(height_m_)));
  w.add_string(s.name);
  const bool person = s.profile != Profile::Object;
  const float radius_m = person ? config_.person_radius_m : config_.agent_radius_m;
  const auto [width, height] = size_of(radius_m);
  const float area = std::numbers::pi_v<float> / 4.0f * width * height;
  for (const Pending& p : s.pending) {
    const Values& v = p.values;
    // tu_id: type id in the high 16 bits, user id in the low: kind and team.
    const int32_t kind = p.class_id % kClassTeamStride;
    const int32_t tu_id = (kind << 16) | p.team;
    if (person) {
      w.begin(kPointerAddress, kPointerTypes);
      w.add_int(p.id);
      w.add_int(tu_id);
      w.add_int(p.class_id);
      w.add_float(v.x);
      w.add_float(v.y);
      w.add_float(v.angle);
      w.add_float(0.0f);                     // shear
      w.add_float((width + height) / 4.0f);  // radius
      w.add_float(1.0f);                     // pressure: standing on the floor
      w.add_float(v.vx);
      w.add_float(v.vy);
      w.add_float(0.0f);  // pressure speed
      w.add_float(v.accel);
      w.add_float(0.0f);  // pressure acceleration
    } else {
      w.begin(kTokenAddress, kTokenTypes);
      w.add_int(p.id);
      w.add_int(tu_id);
      w.add_int(p.class_id);
      add_object_motion(w, v);
    }
    w.begin(kBoundsAddress, kBoundsTypes);
    w.add_int(p.id);
    add_bounds(w, v, width, height, area);
  }
  types_.assign(s.alive.size(), 'i');
  w.begin(kAliveAddress, types_);
  for (const int32_t id : s.alive) w.add_int(id);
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
