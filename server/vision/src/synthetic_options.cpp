// Options of the synthetic camera: parsing, range checks and the canonical string
// (synthetic.hpp documents every key).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>

#include "synthetic_internal.hpp"
#include "throng/vision/synthetic.hpp"

namespace throng::vision {
namespace {

Error bad(std::string_view key, std::string_view value, std::string_view why) {
  return Error{ErrorCode::BadInput, "synthetic: option '" + std::string(key) + "': " +
                                        std::string(why) + ", got '" + std::string(value) + "'"};
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_int64(std::string_view s, int64_t& out) {
  if (s.empty()) return false;
  int64_t v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end) return false;
  out = v;
  return true;
}

bool parse_uint64(std::string_view s, uint64_t& out) {
  if (s.empty() || s[0] == '-') return false;
  uint64_t v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end) return false;
  out = v;
  return true;
}

// Shortest text that parses back to the same double.
std::string num(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, p) : std::string("?");
}

std::string range_text(double lo, double hi) {
  return "a number in [" + num(lo) + ", " + num(hi) + "]";
}

// lights=off@5+on@8
Result<std::vector<LightEvent>> parse_lights(std::string_view key, std::string_view value) {
  std::vector<LightEvent> events;
  if (value.empty() || value == "none") return events;
  size_t pos = 0;
  while (pos <= value.size()) {
    size_t plus = value.find('+', pos);
    if (plus == std::string_view::npos) plus = value.size();
    std::string_view item = value.substr(pos, plus - pos);
    size_t at = item.find('@');
    if (at == std::string_view::npos)
      return bad(key, value, "each event must be off@SECONDS or on@SECONDS");
    std::string_view what = item.substr(0, at);
    double t = 0;
    if (what != "off" && what != "on")
      return bad(key, value, "an event is 'off' or 'on', not '" + std::string(what) + "'");
    if (!parse_double(item.substr(at + 1), t) || t < 0)
      return bad(key, value, "an event's time must be a number of seconds >= 0");
    if (!events.empty() && t < events.back().time_s)
      return bad(key, value, "events must be in ascending time order");
    events.push_back(LightEvent{t, what == "on"});
    pos = plus + 1;
  }
  return events;
}

struct DoubleKey {
  const char* name;
  double SyntheticConfig::*field;
  double lo, hi;
};

constexpr DoubleKey kDoubleKeys[] = {
    {"fps", &SyntheticConfig::fps, 1e-3, 1000},
    {"camera_height", &SyntheticConfig::camera_height_m, 2.5, 50},
    {"fov", &SyntheticConfig::fov_deg, 10, 150},
    {"cx", &SyntheticConfig::cx, -1e6, 1e6},
    {"cy", &SyntheticConfig::cy, -1e6, 1e6},
    {"noise", &SyntheticConfig::noise, 0, 50},
    {"speed", &SyntheticConfig::speed, 0.2, 3},
    {"groups", &SyntheticConfig::groups, 0, 1},
    {"standstill", &SyntheticConfig::standstill, 0, 1},
    {"stop_min", &SyntheticConfig::stop_min_s, 0, 600},
    {"stop_max", &SyntheticConfig::stop_max_s, 0, 600},
    {"empty", &SyntheticConfig::empty_s, 0, 3600},
    {"off_gain", &SyntheticConfig::off_gain, 0.05, 1},
    {"off_gradient", &SyntheticConfig::off_gradient, 0, 1},
    {"drift", &SyntheticConfig::drift, 0, 0.5},
    {"drift_period", &SyntheticConfig::drift_period_s, 1, 36000},
    {"shadow", &SyntheticConfig::shadow, 0, 0.9},
    {"light_azimuth", &SyntheticConfig::light_azimuth_deg, -360, 360},
    {"light_elevation", &SyntheticConfig::light_elevation_deg, 10, 90},
    {"shadow_softness", &SyntheticConfig::shadow_softness, 0, 2},
    {"tilt", &SyntheticConfig::tilt_deg, 0, 60},
};

constexpr const char* kKnownKeys =
    "people, seed, width, height, fps, frames, realtime, camera_height, fov, cx, cy, noise, "
    "speed, groups, standstill, stop_min, stop_max, empty, lights, off_gain, off_gradient, drift, "
    "drift_period, shadow, light_azimuth, light_elevation, shadow_softness, tilt, floor";

Status set_option(SyntheticConfig& c, std::string_view key, std::string_view value) {
  for (const DoubleKey& k : kDoubleKeys) {
    if (key != k.name) continue;
    double v = 0;
    if (!parse_double(value, v) || v < k.lo || v > k.hi)
      return bad(key, value, range_text(k.lo, k.hi));
    c.*k.field = v;
    return Ok{};
  }
  if (key == "people" || key == "width" || key == "height") {
    const int64_t lo = key == "people" ? 0 : 16;
    const int64_t hi = key == "people" ? 500 : 8192;
    int64_t v = 0;
    if (!parse_int64(value, v) || v < lo || v > hi)
      return bad(key, value,
                 "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    (key == "people" ? c.people : key == "width" ? c.width : c.height) = static_cast<int>(v);
    return Ok{};
  }
  if (key == "seed") {
    if (!parse_uint64(value, c.seed)) return bad(key, value, "an unsigned 64-bit integer");
    return Ok{};
  }
  if (key == "frames") {
    int64_t v = 0;
    if (!parse_int64(value, v) || v < 0 || v > (int64_t{1} << 62))
      return bad(key, value, "an integer >= 0 (the number of frames)");
    c.frames = v;
    return Ok{};
  }
  if (key == "realtime") {
    if (value != "0" && value != "1") return bad(key, value, "0 or 1");
    c.realtime = value == "1";
    return Ok{};
  }
  if (key == "floor") {
    if (value != "random" && value != "zebra") return bad(key, value, "random or zebra");
    c.floor = value == "zebra" ? SyntheticFloor::Zebra : SyntheticFloor::Random;
    return Ok{};
  }
  if (key == "lights") {
    auto events = parse_lights(key, value);
    if (!events) return events.error();
    c.lights = std::move(*events);
    return Ok{};
  }
  return Error{ErrorCode::BadInput,
               "synthetic: unknown option '" + std::string(key) + "' (known: " + kKnownKeys + ")"};
}

}  // namespace

Status validate_synthetic_config(const SyntheticConfig& c) {
  for (const DoubleKey& k : kDoubleKeys) {
    const double v = c.*k.field;
    if (!std::isfinite(v) || v < k.lo || v > k.hi)
      return bad(k.name, num(v), range_text(k.lo, k.hi));
  }
  if (c.people < 0 || c.people > 500)
    return bad("people", std::to_string(c.people), "an integer in [0, 500]");
  if (c.width < 16 || c.width > 8192)
    return bad("width", std::to_string(c.width), "an integer in [16, 8192]");
  if (c.height < 16 || c.height > 8192)
    return bad("height", std::to_string(c.height), "an integer in [16, 8192]");
  if (c.stop_max_s < c.stop_min_s)
    return bad("stop_max", num(c.stop_max_s), "at least stop_min (" + num(c.stop_min_s) + ")");
  for (size_t i = 0; i < c.lights.size(); ++i) {
    const double t = c.lights[i].time_s;
    if (!std::isfinite(t) || t < 0 || (i > 0 && t < c.lights[i - 1].time_s))
      return bad("lights", num(t), "event times >= 0 in ascending order");
  }
  return Ok{};
}

Result<SyntheticConfig> parse_synthetic_options(std::string_view opts) {
  SyntheticConfig c;
  size_t pos = 0;
  while (pos < opts.size()) {
    size_t comma = opts.find(',', pos);
    if (comma == std::string_view::npos) comma = opts.size();
    std::string_view item = opts.substr(pos, comma - pos);
    pos = comma + 1;
    if (item.empty()) continue;  // "people=3," or ",,"
    size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      return Error{ErrorCode::BadInput,
                   "synthetic: option '" + std::string(item) + "' has no value (key=value)"};
    Status s = set_option(c, item.substr(0, eq), item.substr(eq + 1));
    if (!s) return s.error();
  }
  Status s = validate_synthetic_config(c);
  if (!s) return s.error();
  return c;
}

std::string format_synthetic_options(const SyntheticConfig& c) {
  std::string s = "people=";
  s.append(std::to_string(c.people)).append(",seed=").append(std::to_string(c.seed));
  s.append(",width=").append(std::to_string(c.width));
  s.append(",height=").append(std::to_string(c.height));
  for (const DoubleKey& k : kDoubleKeys) {
    if (std::string_view(k.name) == "camera_height") {
      if (c.frames >= 0) s.append(",frames=").append(std::to_string(c.frames));
      s += c.realtime ? ",realtime=1" : ",realtime=0";
    }
    s.append(",").append(k.name).append("=").append(num(c.*k.field));
    if (std::string_view(k.name) == "empty" && !c.lights.empty()) {
      s += ",lights=";
      for (size_t i = 0; i < c.lights.size(); ++i)
        s.append(i ? "+" : "")
            .append(c.lights[i].on ? "on@" : "off@")
            .append(num(c.lights[i].time_s));
    }
  }
  if (c.floor == SyntheticFloor::Zebra) s += ",floor=zebra";
  return s;
}

namespace synth {

SyntheticConfig clamp_synthetic_config(SyntheticConfig c) {
  for (const DoubleKey& k : kDoubleKeys) {
    double& v = c.*k.field;
    v = std::isfinite(v) ? std::clamp(v, k.lo, k.hi) : k.lo;
  }
  c.people = std::clamp(c.people, 0, 500);
  c.width = std::clamp(c.width, 16, 8192);
  c.height = std::clamp(c.height, 16, 8192);
  c.stop_max_s = std::max(c.stop_max_s, c.stop_min_s);
  std::vector<LightEvent> lights;
  for (LightEvent ev : c.lights) {
    if (!std::isfinite(ev.time_s)) continue;
    ev.time_s = std::max(ev.time_s, lights.empty() ? 0.0 : lights.back().time_s);
    lights.push_back(ev);
  }
  c.lights = std::move(lights);
  return c;
}

}  // namespace synth
}  // namespace throng::vision
