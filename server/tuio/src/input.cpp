#include "throng/tuio/input.hpp"

#include <algorithm>
#include <cmath>

namespace throng::tuio {

namespace {

constexpr std::string_view kCursorAddress = "/tuio/2Dcur";
constexpr size_t kMaxSourceName = 200;

bool finite(double v) {
  return std::isfinite(v);
}

}  // namespace

const char* input_drop_name(InputDrop d) {
  switch (d) {
    case InputDrop::Malformed:
      return "malformed";
    case InputDrop::NotBundle:
      return "not_bundle";
    case InputDrop::UnknownProfile:
      return "unknown_profile";
    case InputDrop::WrongTypes:
      return "wrong_types";
    case InputDrop::Incomplete:
      return "incomplete";
    case InputDrop::BadValue:
      return "bad_value";
    case InputDrop::Fseq:
      return "fseq";
    case InputDrop::TooManySources:
      return "too_many_sources";
    case InputDrop::TooManyCursors:
      return "too_many_cursors";
  }
  return "unknown";
}

FloorTransform FloorTransform::rectangle(double origin_x, double origin_y, double size_x,
                                         double size_y, double rotation_rad, bool flip_y) {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  // p = origin + R · (size_x u, size_y v'), v' = 1 − v when flipped.
  FloorTransform t;
  const double sy = flip_y ? -size_y : size_y;
  const double ty = flip_y ? size_y : 0.0;  // R · (0, ty) joins the translation
  t.h_ = {c * size_x, -s * sy, origin_x - s * ty, s * size_x, c * sy, origin_y + c * ty, 0, 0, 1};
  return t;
}

sim::Result<FloorTransform> FloorTransform::homography(const std::array<double, 9>& h) {
  for (const double v : h) {
    if (!finite(v)) {
      return sim::Status::error(sim::ErrorCode::InvalidArgument,
                                "the homography's entries must be finite");
    }
  }
  const double det = h[0] * (h[4] * h[8] - h[5] * h[7]) - h[1] * (h[3] * h[8] - h[5] * h[6]) +
                     h[2] * (h[3] * h[7] - h[4] * h[6]);
  if (!(std::fabs(det) > 1e-12)) {
    return sim::Status::error(sim::ErrorCode::InvalidArgument, "the homography is singular");
  }
  FloorTransform t;
  t.h_ = h;
  return t;
}

bool FloorTransform::map(double u, double v, double& x, double& y) const {
  const auto& h = h_;
  const double w = h[6] * u + h[7] * v + h[8];
  if (!(std::fabs(w) > 1e-9)) return false;
  x = (h[0] * u + h[1] * v + h[2]) / w;
  y = (h[3] * u + h[4] * v + h[5]) / w;
  return finite(x) && finite(y);
}

bool FloorTransform::map_velocity(double u, double v, double du, double dv, double& vx,
                                  double& vy) const {
  const auto& h = h_;
  double x = 0, y = 0;
  if (!map(u, v, x, y)) return false;
  const double w = h[6] * u + h[7] * v + h[8];
  // d(p)/d(u, v) of p = (a·q) / (c·q): (a_k − p c_k) / w.
  vx = ((h[0] - x * h[6]) * du + (h[1] - x * h[7]) * dv) / w;
  vy = ((h[3] - y * h[6]) * du + (h[4] - y * h[7]) * dv) / w;
  return finite(vx) && finite(vy);
}

InputDecoder::InputDecoder(InputConfig config) : config_(std::move(config)) {}

size_t InputDecoder::cursor_count() const {
  size_t n = 0;
  for (const auto& [name, s] : out_) n += s.cursors.size();
  return n;
}

std::optional<InputDrop> InputDecoder::receive(std::string_view sender,
                                               std::span<const uint8_t> datagram, double now_s) {
  ++counters_.datagrams;
  std::optional<InputDrop> drop;
  if (read_packet(datagram, packet_) != OscError::None) {
    drop = InputDrop::Malformed;
  } else if (!packet_.bundle) {
    drop = InputDrop::NotBundle;
  } else {
    drop = apply(sender, now_s);
  }
  if (drop) {
    ++counters_.drops[static_cast<size_t>(*drop)];
  } else {
    ++counters_.bundles;
  }
  return drop;
}

std::optional<InputDrop> InputDecoder::apply(std::string_view sender, double now_s) {
  std::string_view source_name;
  bool has_source = false, has_alive = false, has_fseq = false;
  int32_t fseq = 0;
  alive_.clear();
  sets_.clear();
  // First every check, then the change: a dropped bundle leaves no trace.
  for (const OscMessageView& m : packet_.messages) {
    if (m.address != kCursorAddress) return InputDrop::UnknownProfile;
    if (m.types.empty() || m.types[0] != 's') return InputDrop::WrongTypes;
    const std::string_view command = packet_.arg(m, 0).s;
    if (command == "source") {
      if (m.types != "ss" || has_source) return InputDrop::WrongTypes;
      source_name = packet_.arg(m, 1).s;
      if (source_name.size() > kMaxSourceName) return InputDrop::BadValue;
      has_source = true;
    } else if (command == "alive") {
      if (has_alive) return InputDrop::Incomplete;
      if (m.types.find_first_not_of('i', 1) != std::string_view::npos) {
        return InputDrop::WrongTypes;
      }
      if (m.arg_count() - 1 > config_.max_cursors) return InputDrop::TooManyCursors;
      for (size_t k = 1; k < m.arg_count(); ++k) {
        alive_.push_back(static_cast<uint32_t>(packet_.arg(m, k).i));
      }
      has_alive = true;
    } else if (command == "set") {
      if (m.types != "sifffff") return InputDrop::WrongTypes;
      Set s{static_cast<uint32_t>(packet_.arg(m, 1).i), {}};
      s.raw = {packet_.arg(m, 2).f, packet_.arg(m, 3).f, packet_.arg(m, 4).f, packet_.arg(m, 5).f,
               true};
      // Motion acceleration (argument 6) has no use here, but must be a number.
      if (!finite(s.raw.u) || !finite(s.raw.v) || !finite(s.raw.du) || !finite(s.raw.dv) ||
          !finite(packet_.arg(m, 6).f)) {
        return InputDrop::BadValue;
      }
      sets_.push_back(s);
    } else if (command == "fseq") {
      if (m.types != "si") return InputDrop::WrongTypes;
      if (has_fseq) return InputDrop::Incomplete;
      fseq = packet_.arg(m, 1).i;
      has_fseq = true;
    } else {
      return InputDrop::WrongTypes;
    }
  }
  if (!has_alive || !has_fseq) return InputDrop::Incomplete;

  std::string key;
  key.reserve(5 + sender.size() + 1 + source_name.size());
  key.append("tuio:").append(sender).append("/").append(source_name);
  auto it = state_.find(key);
  if (it == state_.end() && state_.size() >= config_.max_sources) return InputDrop::TooManySources;
  bool restart = false;
  // As the reference clients: frames are ordered only by a positive fseq (0 and below, -1 the
  // "redundant bundle" among them, are unordered) and an equal one is the same frame again.
  if (it != state_.end() && fseq > 0 && it->second.has_fseq) {
    const int64_t behind = int64_t{it->second.last_fseq} - fseq;
    if (behind > 0 && behind <= kFseqRestart) return InputDrop::Fseq;
    restart = behind > kFseqRestart;
  }
  if (it == state_.end()) it = state_.emplace(key, State{}).first;
  State& st = it->second;
  if (fseq > 0) {
    st.last_fseq = fseq;
    st.has_fseq = true;
  }
  if (restart) st.cursors.clear();  // its ids start again: not the same people
  // alive decides who is there; set says where.
  std::sort(alive_.begin(), alive_.end());
  alive_.erase(std::unique(alive_.begin(), alive_.end()), alive_.end());
  std::erase_if(st.cursors, [&](const auto& kv) {
    return !std::binary_search(alive_.begin(), alive_.end(), kv.first);
  });
  for (const uint32_t id : alive_) (void)st.cursors.try_emplace(id);
  for (const Set& s : sets_) {
    const auto c = st.cursors.find(s.id);
    if (c != st.cursors.end()) c->second = s.raw;  // a set for an id not alive is ignored
  }

  InputSource& out = out_[key];
  out.name = key;
  out.sequence = restart ? 1 : out.sequence + 1;
  out.received_s = now_s;
  out.cursors.clear();
  for (const auto& [id, raw] : st.cursors) {
    if (!raw.has_set) continue;  // alive, but never placed
    double x = 0, y = 0, vx = 0, vy = 0;
    if (!config_.transform.map(raw.u, raw.v, x, y) ||
        !config_.transform.map_velocity(raw.u, raw.v, raw.du, raw.dv, vx, vy)) {
      continue;  // off to infinity under this homography: not on the floor
    }
    const FloorCursor c{id, static_cast<float>(x), static_cast<float>(y), static_cast<float>(vx),
                        static_cast<float>(vy)};
    // Finite doubles can still be beyond float (a speed of 1e38 TUIO units times the floor's
    // width): such a cursor is nowhere on the floor either.
    if (!finite(c.x) || !finite(c.y) || !finite(c.vx) || !finite(c.vy)) continue;
    out.cursors.push_back(c);
  }
  return std::nullopt;
}

void InputDecoder::forget_older_than(double now_s, double after_s) {
  for (auto it = out_.begin(); it != out_.end();) {
    if (now_s - it->second.received_s > after_s) {
      state_.erase(it->first);
      it = out_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace throng::tuio
