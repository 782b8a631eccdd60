// Scene file parsing and validation. The format is documented in docs/scenes.md.
//
// Structure: nlohmann::json parses the text (a parser callback tracks the JSON pointer of the
// value being read, so that syntax errors and duplicate keys can name it); then Parser walks
// the document in a fixed order (bounds, walls, goals, plans, spawners, crowd, forces, sim,
// field_resolution, cameras, fusion, game, cross checks; the cameras in scene_cameras.cpp).
// Every check throws SceneError{path, what} internally; the two public functions catch it (and
// anything else) and return a Status instead.

#include "throng/scene/scene_loader.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene_json.hpp"
#include "throng/sim/world.hpp"  // kMaxGroupSize

namespace throng::scene {
namespace {

using namespace detail;  // what scene_cameras.cpp shares
using sim::Area;
using sim::CrowdDesc;
using sim::ErrorCode;
using sim::ForceParams;
using sim::GoalDesc;
using sim::PlanDesc;
using sim::PlanEnd;
using sim::PlanOrder;
using sim::Rect;
using sim::Result;
using sim::SceneDesc;
using sim::SpawnerDesc;
using sim::Status;
using sim::Vec2;
using sim::WallSegment;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr size_t kMaxDepth = 32;   // scene files nest 5 levels deep; more is a broken file
constexpr size_t kMaxListed = 24;  // names listed in "expected one of" messages

// ---- Errors -----------------------------------------------------------------------------------

Status scene_error(const std::string& source, const std::string& path, const std::string& what) {
  return Status::error(ErrorCode::InvalidScene,
                       source + ": " + (path.empty() ? std::string("/") : path) + ": " + what);
}

// ---- Formatting -------------------------------------------------------------------------------

std::string describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::string:
      return "the string " + dump(j);
    case json::value_t::object: {
      std::string d = dump(j);
      return d.size() <= 40 ? d : std::string("an object");
    }
    case json::value_t::array: {
      std::string d = dump(j);
      if (d.size() <= 40) return d;
      return "an array of " + std::to_string(j.size()) + " elements";
    }
    default:
      return dump(j);  // numbers, booleans
  }
}

template <typename T>
std::string fmt(T v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string fmt(Vec2 p) {
  return "[" + fmt(p.x) + ", " + fmt(p.y) + "]";
}

std::string fmt(const Rect& r) {
  return "min " + fmt(r.min) + ", max " + fmt(r.max);
}

std::string list_names(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < kMaxListed; ++i) {
    if (i > 0) out += ", ";
    out += quote(names[i]);
  }
  if (names.size() > kMaxListed) out += ", ...";
  return out;
}

// Case-insensitive edit distance counting a swap of neighbours as one edit (optimal string
// alignment), for "did you mean" hints: "tua" is one edit from "tau".
size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
  const size_t w = b.size() + 1;
  std::vector<size_t> d((a.size() + 1) * w);
  for (size_t i = 0; i <= a.size(); ++i) d[i * w] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    for (size_t j = 1; j <= b.size(); ++j) {
      const bool same = lower(a[i - 1]) == lower(b[j - 1]);
      size_t v = std::min(
          {d[(i - 1) * w + j] + 1, d[i * w + j - 1] + 1, d[(i - 1) * w + j - 1] + (same ? 0 : 1)});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1])) {
        v = std::min(v, d[(i - 2) * w + j - 2] + 1);
      }
      d[i * w + j] = v;
    }
  }
  return d[a.size() * w + b.size()];
}

// The closest of `names` to `word`, if close enough to be a likely typo.
std::optional<std::string> suggestion(std::string_view word,
                                      const std::vector<std::string>& names) {
  std::optional<std::string> best;
  size_t best_d = std::numeric_limits<size_t>::max();
  for (const std::string& n : names) {
    const size_t d = edit_distance(word, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  const size_t limit = std::max<size_t>(1, std::min<size_t>(3, word.size() / 3));
  if (best && best_d <= limit) return best;
  return std::nullopt;
}

// "unknown goal "nrth" (did you mean "north"?)" / "...; goals are: ..." / "...: no goals".
std::string unknown_name(std::string_view kind, std::string_view plural, const std::string& name,
                         const std::vector<std::string>& known) {
  std::string msg = "unknown " + std::string(kind) + " " + quote(name);
  if (known.empty()) return msg + ": the scene has no " + std::string(plural);
  if (auto s = suggestion(name, known)) return msg + " (did you mean " + quote(*s) + "?)";
  return msg + "; the " + std::string(plural) + " are " + list_names(known);
}

// ---- Number ranges ----------------------------------------------------------------------------

struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  [[nodiscard]] bool contains(double v) const {
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  [[nodiscard]] std::string text() const {
    if (hi == kInf) return std::string(lo_open ? "> " : ">= ") + fmt(lo);
    if (lo == -kInf) return std::string(hi_open ? "< " : "<= ") + fmt(hi);
    return std::string("in ") + (lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) +
           (hi_open ? ")" : "]");
  }
};

constexpr Range kPositive{0.0, kInf, true, false};
constexpr Range kNonNegative{0.0, kInf, false, false};
constexpr Range kAny{};
constexpr Range closed(double lo, double hi) {
  return {lo, hi, false, false};
}
constexpr Range left_open(double lo, double hi) {
  return {lo, hi, true, false};
}

// ---- Typed readers ----------------------------------------------------------------------------

double read_double(const json& j, const std::string& path, const Range& range) {
  if (!j.is_number()) fail(path, "expected a number, got " + describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(path, "must be finite, got " + describe(j));
  if (!range.contains(v)) fail(path, "must be " + range.text() + ", got " + describe(j));
  return v;
}

float read_float(const json& j, const std::string& path, const Range& range) {
  const double v = read_double(j, path, kAny);
  if (std::fabs(v) > static_cast<double>(std::numeric_limits<float>::max())) {
    fail(path, "is out of range for a 32-bit float, got " + describe(j));
  }
  const auto f = static_cast<float>(v);
  // The range applies to the value the simulator will see (1e-50 is 0 as a float).
  if (!range.contains(static_cast<double>(f))) {
    fail(path, "must be " + range.text() + ", got " + describe(j));
  }
  return f;
}

uint64_t read_integer(const json& j, const std::string& path, uint64_t lo, uint64_t hi) {
  const std::string range = hi == std::numeric_limits<uint64_t>::max()
                                ? ">= " + std::to_string(lo)
                                : "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!j.is_number_integer()) fail(path, "expected an integer " + range + ", got " + describe(j));
  if (!j.is_number_unsigned()) fail(path, "must be " + range + ", got " + describe(j));
  const auto v = j.get<uint64_t>();
  if (v < lo || v > hi) fail(path, "must be " + range + ", got " + describe(j));
  return v;
}

uint32_t read_u32(const json& j, const std::string& path, uint32_t lo = 0,
                  uint32_t hi = std::numeric_limits<uint32_t>::max()) {
  return static_cast<uint32_t>(read_integer(j, path, lo, hi));
}

bool read_bool(const json& j, const std::string& path) {
  if (!j.is_boolean()) fail(path, "expected true or false, got " + describe(j));
  return j.get<bool>();
}

std::string read_name(const json& j, const std::string& path) {
  std::string s = read_string(j, path);
  if (s.empty()) fail(path, "must not be empty");
  return s;
}

const json& read_array(const json& j, const std::string& path, std::string_view of) {
  if (!j.is_array()) fail(path, "expected an array of " + std::string(of) + ", got " + describe(j));
  return j;
}

Vec2 read_point(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) {
    fail(path, "expected an array of 2 numbers [x, y], got " + describe(j));
  }
  return {read_float(j[0], join(path, size_t{0}), kAny),
          read_float(j[1], join(path, size_t{1}), kAny)};
}

}  // namespace

namespace detail {

std::string read_string(const json& j, const std::string& path) {
  if (!j.is_string()) fail(path, "expected a string, got " + describe(j));
  return j.get<std::string>();
}

Object::Object(const json& j, std::string path, const std::vector<std::string_view>& allowed)
    : j_(j), path_(std::move(path)) {
  if (!j.is_object()) fail(path_, "expected an object, got " + describe(j));
  for (std::string_view k : allowed) allowed_.emplace_back(k);
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
    if (auto s = suggestion(key, allowed_)) {
      fail(join(path_, key), "unknown key (did you mean " + quote(*s) + "?)");
    }
    fail(join(path_, key), "unknown key; expected one of " + list_names(allowed_));
  }
}

}  // namespace detail

namespace {

// Optional keys of an object: the field keeps its default when the key is absent.
void read_optional(const Object& o, std::string_view key, float& out, const Range& range) {
  if (const json* v = o.find(key)) out = read_float(*v, o.path(key), range);
}
void read_optional(const Object& o, std::string_view key, uint32_t& out, uint32_t lo, uint32_t hi) {
  if (const json* v = o.find(key)) out = read_u32(*v, o.path(key), lo, hi);
}

Rect read_rect(const json& j, const std::string& path) {
  const Object o(j, path, {"min", "max"});
  const Rect r{read_point(o.required("min"), o.path("min")),
               read_point(o.required("max"), o.path("max"))};
  if (!(r.min.x < r.max.x && r.min.y < r.max.y)) {
    fail(path, "min " + fmt(r.min) + " must be less than max " + fmt(r.max) + " in both x and y");
  }
  return r;
}

Area read_circle(const json& j, const std::string& path) {
  const Object o(j, path, {"center", "radius"});
  const Vec2 c = read_point(o.required("center"), o.path("center"));
  const float r = read_float(o.required("radius"), o.path("radius"), kPositive);
  return Area::make_circle(c, r);
}

struct AreaRead {
  Area area;
  std::string path;  // of the "rect" or "circle" member
};

// An area given as exactly one of the members "rect" or "circle" of `o`.
AreaRead read_area(const Object& o) {
  const json* rect = o.find("rect");
  const json* circle = o.find("circle");
  if (rect != nullptr && circle != nullptr) {
    fail(o.path(), "has both \"rect\" and \"circle\"; an area is one of them");
  }
  if (rect == nullptr && circle == nullptr) fail(o.path(), "needs a \"rect\" or a \"circle\"");
  if (rect != nullptr) {
    const Rect r = read_rect(*rect, o.path("rect"));
    return {Area::make_rect(r.min, r.max), o.path("rect")};
  }
  return {read_circle(*circle, o.path("circle")), o.path("circle")};
}

// ---- Geometry ---------------------------------------------------------------------------------

bool rect_inside(const Rect& inner, const Rect& outer) {
  return inner.min.x >= outer.min.x && inner.min.y >= outer.min.y && inner.max.x <= outer.max.x &&
         inner.max.y <= outer.max.y;
}

// Whether segment a-b touches the closed rectangle r (Liang-Barsky clipping).
bool segment_touches_rect(Vec2 a, Vec2 b, const Rect& r) {
  double t0 = 0.0;
  double t1 = 1.0;
  const double dx = static_cast<double>(b.x) - a.x;
  const double dy = static_cast<double>(b.y) - a.y;
  auto clip = [&t0, &t1](double p, double q) {  // keeps the part with p * t <= q
    if (p == 0.0) return q >= 0.0;
    const double t = q / p;
    if (p < 0.0) {
      if (t > t1) return false;
      t0 = std::max(t0, t);
    } else {
      if (t < t0) return false;
      t1 = std::min(t1, t);
    }
    return true;
  };
  return clip(-dx, static_cast<double>(a.x) - r.min.x) &&
         clip(dx, static_cast<double>(r.max.x) - a.x) &&
         clip(-dy, static_cast<double>(a.y) - r.min.y) &&
         clip(dy, static_cast<double>(r.max.y) - a.y);
}

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const double abx = static_cast<double>(b.x) - a.x;
  const double aby = static_cast<double>(b.y) - a.y;
  const double apx = static_cast<double>(p.x) - a.x;
  const double apy = static_cast<double>(p.y) - a.y;
  const double len2 = abx * abx + aby * aby;
  const double t = len2 > 0.0 ? std::clamp((apx * abx + apy * aby) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(apx - t * abx, apy - t * aby);
}

bool segment_touches_area(const WallSegment& w, const Area& area) {
  if (area.is_circle()) {
    return point_segment_distance(area.center, w.a, w.b) <= static_cast<double>(area.radius);
  }
  return segment_touches_rect(w.a, w.b, area.rect);
}

uint64_t cell_count(const Rect& r, double cell) {
  const double nx = std::ceil(static_cast<double>(r.width()) / cell);
  const double ny = std::ceil(static_cast<double>(r.height()) / cell);
  const double n = std::max(nx, 1.0) * std::max(ny, 1.0);
  return n >= 1e18 ? uint64_t{1000000000000000000} : static_cast<uint64_t>(n);
}

// Every float member of ForceParams, by its C++ name (the two bools are read apart): the
// scene's "forces" keys and the operator's SetForceParam names.
struct ForceField {
  std::string_view key;
  float ForceParams::*member;
  Range range;
};
constexpr double kPi = 3.14159265358979323846;
constexpr std::array<ForceField, 19> kForceFields{{
    {"tau", &ForceParams::tau, kPositive},
    {"speed_cap_factor", &ForceParams::speed_cap_factor, kPositive},
    {"A", &ForceParams::A, kNonNegative},
    {"B", &ForceParams::B, kPositive},
    {"k", &ForceParams::k, kNonNegative},
    {"kappa", &ForceParams::kappa, kNonNegative},
    {"mass", &ForceParams::mass, kPositive},
    {"anisotropy", &ForceParams::anisotropy, closed(0, 1)},
    {"cutoff", &ForceParams::cutoff, kPositive},
    {"fix_epsilon", &ForceParams::fix_epsilon, kNonNegative},
    {"fix_upsilon", &ForceParams::fix_upsilon, kNonNegative},
    {"beta1", &ForceParams::beta1, kNonNegative},
    {"beta2", &ForceParams::beta2, kNonNegative},
    {"beta3", &ForceParams::beta3, kNonNegative},
    {"group_d0", &ForceParams::group_d0, kNonNegative},
    {"vision_half_angle", &ForceParams::vision_half_angle, left_open(0, kPi + 1e-6)},
    {"follow_distance", &ForceParams::follow_distance, kNonNegative},
    {"follow_lookahead", &ForceParams::follow_lookahead, kNonNegative},
    {"max_acceleration", &ForceParams::max_acceleration, kPositive},
}};
// ForceParams is all floats and two bools (padded to a float's size): a member added to it
// must be added to this table and to docs/scenes.md.
static_assert(sizeof(ForceParams) == sizeof(float) * (kForceFields.size() + 1),
              "ForceParams changed: update the forces table of the scene loader");

// ---- The scene --------------------------------------------------------------------------------

class Parser {
public:
  SceneDesc parse(const json& doc) {
    // "tuio" is throng-server's output policy (docs/tuio.md), read and checked there.
    const Object root(
        doc, "",
        {"name", "description", "bounds", "walls", "goals", "plans", "spawners", "crowd", "forces",
         "sim", "field_resolution", "cameras", "fusion", "game", "tuio"});
    if (const json* j = root.find("name")) scene_.name = read_string(*j, root.path("name"));
    if (const json* j = root.find("description")) read_string(*j, root.path("description"));
    scene_.bounds = read_rect(root.required("bounds"), root.path("bounds"));
    if (const json* j = root.find("walls")) parse_walls(*j, root.path("walls"));
    if (const json* j = root.find("goals")) parse_goals(*j, root.path("goals"));
    if (const json* j = root.find("plans")) parse_plans(*j, root.path("plans"));
    if (const json* j = root.find("spawners")) parse_spawners(*j, root.path("spawners"));
    if (const json* j = root.find("crowd")) parse_crowd(*j, root.path("crowd"));
    if (const json* j = root.find("forces")) parse_forces(*j, root.path("forces"));
    if (const json* j = root.find("sim")) parse_sim(*j, root.path("sim"));
    if (const json* j = root.find("field_resolution")) {
      scene_.field_resolution = read_float(*j, root.path("field_resolution"), left_open(0, 5));
      resolution_given_ = true;
    }
    if (const json* j = root.find("cameras"))
      scene_.cameras = parse_cameras(*j, root.path("cameras"));
    if (const json* j = root.find("fusion")) parse_fusion(*j, root.path("fusion"));
    if (const json* j = root.find("game")) parse_game(*j, root.path("game"));
    check_grids();
    return std::move(scene_);
  }

private:
  // ---- fusion and game (docs/game.md) ---------------------------------------------------------
  void parse_fusion(const json& j, const std::string& path) {
    sim::FusionDesc& f = scene_.fusion;
    const Object o(
        j, path,
        {"max_extrapolation", "late", "ghost_timeout", "reassociate", "reassociate_growth", "merge",
         "merge_speed", "ghost_min_speed", "ghost_horizon", "max_correction"});
    read_optional(o, "max_extrapolation", f.max_extrapolation_s, closed(0, 5));
    read_optional(o, "late", f.late_s, left_open(0, 60));
    read_optional(o, "ghost_timeout", f.ghost_timeout_s, closed(0, 3600));
    read_optional(o, "reassociate", f.reassociate_m, closed(0, 20));
    read_optional(o, "reassociate_growth", f.reassociate_growth_mps, closed(0, 5));
    read_optional(o, "merge", f.merge_m, closed(0, 5));
    read_optional(o, "merge_speed", f.merge_speed_mps, closed(0, 10));
    read_optional(o, "ghost_min_speed", f.ghost_min_speed, closed(0, 3));
    read_optional(o, "ghost_horizon", f.ghost_horizon_s, left_open(0, 10));
    read_optional(o, "max_correction", f.max_correction_mps, left_open(0, 20));
    read_optional(o, "max_people", f.max_people, 1, 100000);
  }

  void parse_game(const json& j, const std::string& path) {
    sim::GameDesc& g = scene_.game;
    const Object o(j, path, {"mode", "teams", "players", "installation", "herding", "evacuation"});
    if (const json* v = o.find("mode")) {
      const std::string m = read_string(*v, o.path("mode"));
      if (m == "installation") {
        g.mode = sim::GameMode::Installation;
      } else if (m == "herding") {
        g.mode = sim::GameMode::Herding;
      } else if (m == "evacuation") {
        g.mode = sim::GameMode::Evacuation;
      } else {
        fail(o.path("mode"), "unknown mode " + quote(m) +
                                 "; expected \"installation\", \"herding\" or \"evacuation\"");
      }
    }
    if (const json* v = o.find("teams")) parse_teams(*v, o.path("teams"));
    if (const json* v = o.find("players")) {
      const Object p(*v, o.path("players"), {"max_speed", "max_accel"});
      read_optional(p, "max_speed", g.players.max_speed, left_open(0, 10));
      read_optional(p, "max_accel", g.players.max_accel, left_open(0, 100));
    }
    if (const json* v = o.find("installation")) parse_installation(*v, o.path("installation"));
    if (const json* v = o.find("herding")) parse_herding(*v, o.path("herding"));
    if (const json* v = o.find("evacuation")) parse_evacuation(*v, o.path("evacuation"));
    if (g.mode == sim::GameMode::Evacuation && g.evacuation.exits.empty()) {
      fail(o.path("mode"), "evacuation needs exits (game/evacuation/exits)");
    }
  }

  void parse_teams(const json& j, const std::string& path) {
    sim::TeamsDesc& t = scene_.game.teams;
    const Object o(
        j, path,
        {"size", "recruit_radius", "spawn_missing", "disband_delay", "reform_delay", "plan"});
    read_optional(o, "size", t.size, 0, 15);  // with the leader, a full group of 16
    read_optional(o, "recruit_radius", t.recruit_radius, closed(0, 100));
    if (const json* v = o.find("spawn_missing"))
      t.spawn_missing = read_bool(*v, o.path("spawn_missing"));
    read_optional(o, "disband_delay", t.disband_delay_s, closed(0, 3600));
    read_optional(o, "reform_delay", t.reform_delay_s, closed(0, 3600));
    if (const json* v = o.find("plan")) {
      const std::string name = read_string(*v, o.path("plan"));
      const auto it = plan_index_.find(name);
      if (it == plan_index_.end())
        fail(o.path("plan"), unknown_name("plan", "plans", name, plan_names_));
      t.plan = it->second;
    }
  }

  void parse_installation(const json& j, const std::string& path) {
    sim::InstallationDesc& d = scene_.game.installation;
    const Object o(j, path,
                   {"reaction", "evade_radius", "still_speed", "still_seconds", "curious_radius",
                    "curious_max", "gather_distance"});
    if (const json* v = o.find("reaction")) {
      const std::string r = read_string(*v, o.path("reaction"));
      if (r == "evade") {
        d.reaction = sim::Reaction::Evade;
      } else if (r == "curious") {
        d.reaction = sim::Reaction::Curious;
      } else {
        fail(o.path("reaction"),
             "unknown reaction " + quote(r) + "; expected \"evade\" or \"curious\"");
      }
    }
    read_optional(o, "evade_radius", d.evade_radius, closed(0, 50));
    read_optional(o, "still_speed", d.still_speed, closed(0, 2));
    read_optional(o, "still_seconds", d.still_seconds, closed(0, 600));
    read_optional(o, "curious_radius", d.curious_radius, closed(0, 100));
    read_optional(o, "gather_distance", d.gather_distance, closed(0.3, 20));
    read_optional(o, "curious_max", d.curious_max, 0, 1000);
  }

  void parse_herding(const json& j, const std::string& path) {
    sim::HerdingDesc& h = scene_.game.herding;
    const Object o(
        j, path,
        {"zones", "round_seconds", "rounds", "target_score", "break_seconds", "captured_cooldown"});
    if (const json* zl = o.find("zones")) {
      const std::string zp = o.path("zones");
      read_array(*zl, zp, "zones");
      for (size_t i = 0; i < zl->size(); ++i) {
        const Object z((*zl)[i], join(zp, i), {"name", "rect", "circle", "team"});
        sim::ZoneDesc zone;
        zone.name = read_name(z.required("name"), z.path("name"));
        for (const sim::ZoneDesc& other : h.zones) {
          if (other.name == zone.name)
            fail(z.path("name"), "duplicate zone name " + quote(zone.name));
        }
        const AreaRead a = read_area(z);
        check_inside_bounds(a.area.bounds(), a.path);
        zone.area = a.area;
        if (const json* t = z.find("team"))
          zone.team = static_cast<uint8_t>(read_u32(*t, z.path("team"), 0, 255));
        h.zones.push_back(std::move(zone));
      }
    }
    read_optional(o, "round_seconds", h.round_seconds, left_open(0, 86400));
    read_optional(o, "rounds", h.rounds, 0, 100000);
    read_optional(o, "target_score", h.target_score, 0, 1000000);
    read_optional(o, "break_seconds", h.break_seconds, closed(0, 3600));
    read_optional(o, "captured_cooldown", h.captured_cooldown_s, closed(0, 3600));
  }

  // Each exit gets a sink plan of its own ("evacuate <exit>"), so a group can be sent to its
  // nearest exit and counted there.
  void parse_evacuation(const json& j, const std::string& path) {
    sim::EvacuationDesc& e = scene_.game.evacuation;
    const Object o(j, path, {"exits", "report_interval"});
    if (const json* xl = o.find("exits")) {
      const std::string xp = o.path("exits");
      read_array(*xl, xp, "goal names");
      for (size_t k = 0; k < xl->size(); ++k) {
        const std::string gp = join(xp, k);
        const std::string name = read_string((*xl)[k], gp);
        const auto it = goal_index_.find(name);
        if (it == goal_index_.end()) fail(gp, unknown_name("goal", "goals", name, goal_names_));
        if (std::find(e.exits.begin(), e.exits.end(), it->second) != e.exits.end())
          fail(gp, "exit " + quote(name) + " is listed twice");
        PlanDesc plan;
        plan.name = "evacuate " + name;
        plan.goals = {it->second};
        plan.order = PlanOrder::Sequence;
        plan.end = PlanEnd::Sink;
        e.exits.push_back(it->second);
        e.exit_plans.push_back(static_cast<uint32_t>(scene_.plans.size()));
        scene_.plans.push_back(std::move(plan));
      }
    }
    read_optional(o, "report_interval", e.report_interval_s, left_open(0, 3600));
  }

  void check_inside_bounds(const Rect& r, const std::string& path) const {
    if (!rect_inside(r, scene_.bounds)) {
      fail(path, "reaches outside the scene bounds (it covers " + fmt(r) + "; the bounds are " +
                     fmt(scene_.bounds) + ")");
    }
  }

  Vec2 read_wall_point(const json& j, const std::string& path) const {
    const Vec2 p = read_point(j, path);
    if (!scene_.bounds.contains(p)) {
      fail(path, "point " + fmt(p) + " lies outside the scene bounds (" + fmt(scene_.bounds) + ")");
    }
    return p;
  }

  void add_wall(Vec2 a, Vec2 b, const std::string& wall_path) {
    scene_.walls.push_back({a, b});
    wall_paths_.push_back(wall_path);
  }

  void parse_walls(const json& list, const std::string& path) {
    read_array(list, path, "walls");
    for (size_t i = 0; i < list.size(); ++i) {
      const Object o(list[i], join(path, i), {"name", "segment", "polyline", "closed", "rect"});
      if (const json* j = o.find("name")) read_string(*j, o.path("name"));
      const int kinds = int{o.has("segment")} + int{o.has("polyline")} + int{o.has("rect")};
      if (kinds != 1) {
        fail(o.path(), "a wall is exactly one of \"segment\", \"polyline\" or \"rect\"");
      }
      if (o.has("closed") && !o.has("polyline")) {
        fail(o.path("closed"), "only applies to a \"polyline\"");
      }
      if (const json* j = o.find("segment")) {
        const std::string sp = o.path("segment");
        if (!j->is_array() || j->size() != 2) {
          fail(sp, "expected an array of 2 points [[x, y], [x, y]], got " + describe(*j));
        }
        const Vec2 a = read_wall_point((*j)[0], join(sp, size_t{0}));
        const Vec2 b = read_wall_point((*j)[1], join(sp, size_t{1}));
        if (a.x == b.x && a.y == b.y) fail(sp, "has zero length (both ends are " + fmt(a) + ")");
        add_wall(a, b, o.path());
      } else if (const json* pl = o.find("polyline")) {
        const std::string pp = o.path("polyline");
        const bool closed = o.has("closed") && read_bool(o.required("closed"), o.path("closed"));
        if (!pl->is_array() || pl->size() < 2) {
          fail(pp, "expected an array of at least 2 points [x, y], got " + describe(*pl));
        }
        if (closed && pl->size() < 3) fail(pp, "a closed polyline needs at least 3 points");
        std::vector<Vec2> pts;
        for (size_t k = 0; k < pl->size(); ++k) {
          const Vec2 p = read_wall_point((*pl)[k], join(pp, k));
          if (k > 0 && p.x == pts.back().x && p.y == pts.back().y) {
            fail(join(pp, k), "repeats the previous point " + fmt(p) + " (zero-length wall)");
          }
          pts.push_back(p);
        }
        if (closed && pts.back().x == pts.front().x && pts.back().y == pts.front().y) {
          fail(join(pp, pts.size() - 1),
               "repeats the first point; \"closed\": true adds the closing segment itself");
        }
        for (size_t k = 0; k + 1 < pts.size(); ++k) add_wall(pts[k], pts[k + 1], o.path());
        if (closed) add_wall(pts.back(), pts.front(), o.path());
      } else {
        const Rect r = read_rect(o.required("rect"), o.path("rect"));
        check_inside_bounds(r, o.path("rect"));
        const Vec2 c0 = r.min;
        const Vec2 c1{r.max.x, r.min.y};
        const Vec2 c2 = r.max;
        const Vec2 c3{r.min.x, r.max.y};
        add_wall(c0, c1, o.path());
        add_wall(c1, c2, o.path());
        add_wall(c2, c3, o.path());
        add_wall(c3, c0, o.path());
      }
    }
  }

  void parse_goals(const json& list, const std::string& path) {
    read_array(list, path, "goals");
    for (size_t i = 0; i < list.size(); ++i) {
      const Object o(list[i], join(path, i), {"name", "rect", "circle", "field_bounds"});
      GoalDesc g;
      g.name = read_name(o.required("name"), o.path("name"));
      if (const auto it = goal_index_.find(g.name); it != goal_index_.end()) {
        fail(o.path("name"), "duplicate goal name " + quote(g.name) + " (also " +
                                 join(path, size_t{it->second}) + ")");
      }
      const AreaRead a = read_area(o);
      check_inside_bounds(a.area.bounds(), a.path);
      g.area = a.area;
      if (const json* j = o.find("field_bounds")) {
        const Rect fb = read_rect(*j, o.path("field_bounds"));
        check_inside_bounds(fb, o.path("field_bounds"));
        if (!rect_inside(g.area.bounds(), fb)) {
          fail(o.path("field_bounds"),
               "must contain the goal's area (" + fmt(g.area.bounds()) + "), but is " + fmt(fb));
        }
        g.field_bounds = fb;
      }
      goal_index_.emplace(g.name, static_cast<uint32_t>(i));
      goal_names_.push_back(g.name);
      scene_.goals.push_back(std::move(g));
    }
  }

  void parse_plans(const json& list, const std::string& path) {
    read_array(list, path, "plans");
    for (size_t i = 0; i < list.size(); ++i) {
      const Object o(list[i], join(path, i), {"name", "goals", "order", "end", "respawn", "dwell"});
      PlanDesc p;
      p.name = read_name(o.required("name"), o.path("name"));
      if (const auto it = plan_index_.find(p.name); it != plan_index_.end()) {
        fail(o.path("name"), "duplicate plan name " + quote(p.name) + " (also " +
                                 join(path, size_t{it->second}) + ")");
      }
      const json& goals = read_array(o.required("goals"), o.path("goals"), "goal names");
      if (goals.empty()) fail(o.path("goals"), "must name at least one goal");
      for (size_t k = 0; k < goals.size(); ++k) {
        const std::string gp = join(o.path("goals"), k);
        const std::string name = read_string(goals[k], gp);
        const auto it = goal_index_.find(name);
        if (it == goal_index_.end()) fail(gp, unknown_name("goal", "goals", name, goal_names_));
        p.goals.push_back(it->second);
      }
      if (const json* j = o.find("order")) {
        const std::string s = read_string(*j, o.path("order"));
        if (s == "sequence") {
          p.order = PlanOrder::Sequence;
        } else if (s == "random") {
          p.order = PlanOrder::Random;
        } else {
          fail(o.path("order"), "expected \"sequence\" or \"random\", got " + describe(*j));
        }
      }
      if (const json* j = o.find("end")) {
        const std::string s = read_string(*j, o.path("end"));
        if (s == "loop") {
          p.end = PlanEnd::Loop;
        } else if (s == "sink") {
          p.end = PlanEnd::Sink;
        } else if (s == "stop") {
          p.end = PlanEnd::Stop;
        } else {
          fail(o.path("end"), "expected \"loop\", \"sink\" or \"stop\", got " + describe(*j));
        }
      }
      if (const json* j = o.find("respawn")) {
        p.respawn = read_bool(*j, o.path("respawn"));
        if (p.respawn && p.end != PlanEnd::Sink) {
          fail(o.path("respawn"), "true needs \"end\": \"sink\" (only sinking agents respawn)");
        }
      }
      if (const json* j = o.find("dwell")) {
        const std::string dp = o.path("dwell");
        if (!j->is_array() || j->size() != 2 || !(*j)[0].is_number() || !(*j)[1].is_number()) {
          fail(dp, "expected an array of 2 numbers [min, max] (seconds), got " + describe(*j));
        }
        p.dwell_min = read_float((*j)[0], join(dp, size_t{0}), kNonNegative);
        p.dwell_max = read_float((*j)[1], join(dp, size_t{1}), kNonNegative);
        if (p.dwell_min > p.dwell_max) {
          fail(dp, "min " + fmt(p.dwell_min) + " must not exceed max " + fmt(p.dwell_max));
        }
      }
      plan_index_.emplace(p.name, static_cast<uint32_t>(i));
      plan_names_.push_back(p.name);
      scene_.plans.push_back(std::move(p));
    }
  }

  void parse_groups(const json& j, const std::string& path, sim::GroupSizes& groups) const {
    const Object o(j, path, {"sizes", "weights"});
    const json& sizes = read_array(o.required("sizes"), o.path("sizes"), "group sizes");
    if (sizes.empty()) fail(o.path("sizes"), "must list at least one group size");
    groups.sizes.clear();
    for (size_t k = 0; k < sizes.size(); ++k) {
      groups.sizes.push_back(read_u32(sizes[k], join(o.path("sizes"), k), 1, sim::kMaxGroupSize));
    }
    groups.weights.assign(groups.sizes.size(), 1.0f);
    if (const json* w = o.find("weights")) {
      const std::string wp = o.path("weights");
      read_array(*w, wp, "weights");
      if (w->size() != sizes.size()) {
        fail(wp, "has " + std::to_string(w->size()) + " entries but \"sizes\" has " +
                     std::to_string(sizes.size()) + "; give one weight per size");
      }
      double sum = 0.0;
      for (size_t k = 0; k < w->size(); ++k) {
        groups.weights[k] = read_float((*w)[k], join(wp, k), kNonNegative);
        sum += static_cast<double>(groups.weights[k]);
      }
      if (!(sum > 0.0) || !std::isfinite(sum)) fail(wp, "must not all be zero");
    }
  }

  void parse_spawners(const json& list, const std::string& path) {
    read_array(list, path, "spawners");
    for (size_t i = 0; i < list.size(); ++i) {
      const Object o(list[i], join(path, i),
                     {"name", "area", "plan", "initial", "rate", "total", "groups"});
      SpawnerDesc s;
      if (const json* j = o.find("name")) s.name = read_string(*j, o.path("name"));
      const Object area(o.required("area"), o.path("area"), {"rect", "circle"});
      const AreaRead a = read_area(area);
      check_inside_bounds(a.area.bounds(), a.path);
      for (size_t w = 0; w < scene_.walls.size(); ++w) {
        const WallSegment& seg = scene_.walls[w];
        if (segment_touches_area(seg, a.area)) {
          fail(a.path, "overlaps the wall " + wall_paths_[w] + " (segment " + fmt(seg.a) + " to " +
                           fmt(seg.b) + "); spawn areas must be clear of walls");
        }
      }
      s.area = a.area;
      if (const json* j = o.find("plan")) {
        const std::string name = read_string(*j, o.path("plan"));
        const auto it = plan_index_.find(name);
        if (it == plan_index_.end()) {
          fail(o.path("plan"), unknown_name("plan", "plans", name, plan_names_));
        }
        s.plan = it->second;
      } else if (scene_.plans.empty()) {
        fail(o.path("plan"),
             "required key is missing (a spawner follows a plan; with none given "
             "it takes the first, and the scene has no plans)");
      } else {
        s.plan = 0;
      }
      if (const json* j = o.find("initial")) s.initial = read_u32(*j, o.path("initial"));
      if (const json* j = o.find("rate")) s.rate = read_float(*j, o.path("rate"), kNonNegative);
      if (const json* j = o.find("total")) s.total = read_u32(*j, o.path("total"));
      if (const json* j = o.find("groups")) parse_groups(*j, o.path("groups"), s.groups);
      scene_.spawners.push_back(std::move(s));
    }
  }

  // lo_key's value must not exceed hi_key's; the error names whichever of the two the file set
  // (the later one when both are set).
  static void check_order(const Object& o, std::string_view lo_key, float lo,
                          std::string_view hi_key, float hi) {
    if (lo <= hi) return;
    const std::string path = o.has(hi_key) ? o.path(hi_key) : o.path(lo_key);
    fail(path, std::string(lo_key) + " (" + fmt(lo) + ") must not exceed " + std::string(hi_key) +
                   " (" + fmt(hi) + ")");
  }

  void parse_crowd(const json& j, const std::string& path) {
    struct Field {
      std::string_view key;
      float CrowdDesc::*member;
      Range range;
    };
    // Bounds are sanity limits against unit mistakes (cm for m, km/h for m/s).
    static constexpr std::array<Field, 7> kFields{{
        {"speed_mean", &CrowdDesc::speed_mean, left_open(0, 10)},
        {"speed_sd", &CrowdDesc::speed_sd, closed(0, 10)},
        {"speed_min", &CrowdDesc::speed_min, left_open(0, 10)},
        {"speed_max", &CrowdDesc::speed_max, left_open(0, 10)},
        {"radius_min", &CrowdDesc::radius_min, left_open(0, 1)},
        {"radius_max", &CrowdDesc::radius_max, left_open(0, 1)},
        {"tracked_radius", &CrowdDesc::tracked_radius, left_open(0, 1)},
    }};
    std::vector<std::string_view> keys;
    for (const Field& fd : kFields) keys.push_back(fd.key);
    const Object o(j, path, keys);
    CrowdDesc& c = scene_.crowd;
    for (const Field& f : kFields) {
      if (const json* v = o.find(f.key)) c.*f.member = read_float(*v, o.path(f.key), f.range);
    }
    check_order(o, "speed_min", c.speed_min, "speed_mean", c.speed_mean);
    check_order(o, "speed_mean", c.speed_mean, "speed_max", c.speed_max);
    check_order(o, "radius_min", c.radius_min, "radius_max", c.radius_max);
  }

  void parse_forces(const json& j, const std::string& path) {
    std::vector<std::string_view> keys{"sliding_fix", "fix_on_tangential"};
    for (const ForceField& fd : kForceFields) keys.push_back(fd.key);
    const Object o(j, path, keys);
    ForceParams& f = scene_.sim.force;
    for (const ForceField& fd : kForceFields) {
      if (const json* v = o.find(fd.key)) f.*fd.member = read_float(*v, o.path(fd.key), fd.range);
    }
    if (const json* v = o.find("sliding_fix")) f.sliding_fix = read_bool(*v, o.path("sliding_fix"));
    if (const json* v = o.find("fix_on_tangential"))
      f.fix_on_tangential = read_bool(*v, o.path("fix_on_tangential"));
    if (o.has("cutoff")) cutoff_path_ = o.path("cutoff");
  }

  void parse_sim(const json& j, const std::string& path) {
    const Object o(j, path, {"dt", "seed", "reorder_interval"});
    // Explicit integration of body forces (k = 1.2e5 kg/s^2, 80 kg) is unstable long before
    // dt = 0.1 s; larger steps are always a mistake.
    if (const json* v = o.find("dt"))
      scene_.sim.dt = read_double(*v, o.path("dt"), left_open(0, 0.1));
    if (const json* v = o.find("seed")) {
      scene_.sim.seed = read_integer(*v, o.path("seed"), 0, std::numeric_limits<uint64_t>::max());
    }
    if (const json* v = o.find("reorder_interval")) {
      scene_.sim.reorder_interval = read_u32(*v, o.path("reorder_interval"), 1);
    }
  }

  // Cross checks between sections, and the size of the grids the simulator will allocate.
  void check_grids() const {
    const ForceParams& f = scene_.sim.force;
    const CrowdDesc& c = scene_.crowd;
    const float body = std::max(c.radius_max, c.tracked_radius);
    if (f.cutoff < 2.0f * body) {
      // Crowd radii are at most 1 m, so only a cutoff set below the 2 m default gets here.
      fail(cutoff_path_.empty() ? std::string("/forces/cutoff") : cutoff_path_,
           "forces.cutoff (" + fmt(f.cutoff) +
               " m) must be at least twice the largest body radius (" + fmt(body) +
               " m), or touching agents would not interact");
    }
    const uint64_t grid = cell_count(scene_.bounds, static_cast<double>(f.cutoff));
    if (grid > kMaxGridCells) {
      fail(cutoff_path_.empty() ? std::string("/bounds") : cutoff_path_,
           "the neighbour grid (bounds in cells of forces.cutoff = " + fmt(f.cutoff) + " m) has " +
               std::to_string(grid) + " cells, more than the limit of " +
               std::to_string(kMaxGridCells));
    }
    for (size_t g = 0; g < scene_.goals.size(); ++g) {
      const GoalDesc& goal = scene_.goals[g];
      const Rect field = goal.field_bounds.value_or(scene_.bounds);
      const uint64_t cells = cell_count(field, static_cast<double>(scene_.field_resolution));
      if (cells > kMaxFieldCells) {
        const std::string path = resolution_given_   ? std::string("/field_resolution")
                                 : goal.field_bounds ? join(join("/goals", g), "field_bounds")
                                                     : std::string("/bounds");
        fail(path, "the navigation field of goal " + quote(goal.name) + " has " +
                       std::to_string(cells) + " cells of " + fmt(scene_.field_resolution) +
                       " m, more than the limit of " + std::to_string(kMaxFieldCells) +
                       " (use a coarser field_resolution or smaller field_bounds)");
      }
    }
  }

  SceneDesc scene_;
  std::vector<std::string> wall_paths_;  // JSON path of the wall each segment came from
  std::map<std::string, uint32_t, std::less<>> goal_index_;
  std::vector<std::string> goal_names_;
  std::map<std::string, uint32_t, std::less<>> plan_index_;
  std::vector<std::string> plan_names_;
  std::string cutoff_path_;
  bool resolution_given_ = false;
};

// ---- Syntax -----------------------------------------------------------------------------------

// Follows the parser to know the JSON pointer of the value being read (for syntax errors),
// rejects repeated keys (nlohmann keeps the last silently) and bounds the nesting depth.
class Tracker {
public:
  bool on_event(json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (frames_.size() >= kMaxDepth) {
          fail(location(), "nesting is deeper than " + std::to_string(kMaxDepth) + " levels");
        }
        frames_.push_back(Frame{event == json::parse_event_t::array_start, 0, {}, false, {}});
        break;
      case json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        f.has_key = true;
        if (!f.keys.insert(f.key).second && !duplicate) {
          duplicate = SceneError{location(), "duplicate key (a JSON object must not repeat a key)"};
        }
        break;
      }
      case json::parse_event_t::value:
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!frames_.empty()) frames_.pop_back();
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
        break;
    }
    return true;
  }

  [[nodiscard]] std::string location() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.array) {
        path = join(path, f.index);
      } else if (f.has_key) {
        path = join(path, f.key);
      }
    }
    return path;
  }

  std::optional<SceneError> duplicate;

private:
  struct Frame {
    bool array = false;
    size_t index = 0;  // arrays: elements read so far (the index of the current one)
    std::string key;   // objects: the current key
    bool has_key = false;
    std::set<std::string, std::less<>> keys;
  };
  std::vector<Frame> frames_;
};

// "line 3, column 14 (byte offset 57)" for nlohmann's 1-based byte count of the last read char.
std::string position(const std::string& text, size_t byte) {
  const size_t offset = std::min(byte == 0 ? size_t{0} : byte - 1, text.size());
  size_t line = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(offset - line_start + 1) +
         " (byte offset " + std::to_string(offset) + ")";
}

// nlohmann's message without its "[json.exception.parse_error.101] parse error at ...: " prefix.
std::string json_message(const std::exception& e) {
  std::string s = e.what();
  if (!s.empty() && s.front() == '[') {
    if (const size_t p = s.find("] "); p != std::string::npos) s.erase(0, p + 2);
  }
  if (s.rfind("parse error", 0) == 0) {
    if (const size_t p = s.find(": "); p != std::string::npos) s.erase(0, p + 2);
  }
  return s;
}

}  // namespace

sim::Status set_force_param(sim::ForceParams& params, std::string_view name, double value) {
  for (const ForceField& fd : kForceFields) {
    if (fd.key != name) continue;
    if (!std::isfinite(value) || !fd.range.contains(value)) {
      return Status::error(ErrorCode::InvalidArgument, "force parameter " + std::string(name) +
                                                           " must be " + fd.range.text() +
                                                           ", got " + fmt(value));
    }
    params.*fd.member = static_cast<float>(value);
    return Status::success();
  }
  if (name == "sliding_fix" || name == "fix_on_tangential") {
    if (value != 0.0 && value != 1.0)
      return Status::error(ErrorCode::InvalidArgument, std::string(name) + " must be 0 or 1");
    (name == "sliding_fix" ? params.sliding_fix : params.fix_on_tangential) = value != 0.0;
    return Status::success();
  }
  std::vector<std::string> names{"sliding_fix", "fix_on_tangential"};
  for (const ForceField& fd : kForceFields) names.emplace_back(fd.key);
  return Status::error(ErrorCode::NotFound, "no force parameter " + quote(name) +
                                                "; expected one of " + list_names(names));
}

sim::Result<sim::SceneDesc> parse_scene(const std::string& json_text,
                                        const std::string& source_name) {
  const std::string source = source_name.empty() ? std::string("<scene>") : source_name;
  try {
    Tracker tracker;
    json doc;
    try {
      doc = json::parse(json_text,
                        [&tracker](int /*depth*/, json::parse_event_t event, json& parsed) {
                          return tracker.on_event(event, parsed);
                        });
    } catch (const json::parse_error& e) {
      return scene_error(source, tracker.location(),
                         position(json_text, e.byte) + ": " + json_message(e));
    } catch (const json::exception& e) {  // e.g. out_of_range.406, number overflow
      return scene_error(source, tracker.location(), json_message(e));
    }
    if (tracker.duplicate)
      return scene_error(source, tracker.duplicate->path, tracker.duplicate->what);
    Parser parser;
    return parser.parse(doc);
  } catch (const SceneError& e) {
    return scene_error(source, e.path, e.what);
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::InvalidScene, source + ": internal error: " + e.what());
  } catch (...) {
    return Status::error(ErrorCode::InvalidScene, source + ": internal error");
  }
}

sim::Result<sim::SceneDesc> load_scene_file(const std::string& path) {
  try {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      return Status::error(ErrorCode::NotFound, path + ": is a directory, not a scene file");
    }
    errno = 0;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      const int err = errno;
      return Status::error(
          ErrorCode::NotFound,
          path + ": cannot open" + (err != 0 ? ": " + std::generic_category().message(err) : ""));
    }
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxSceneFileBytes) {
      return Status::error(ErrorCode::InvalidScene, path + ": is " + std::to_string(size) +
                                                        " bytes, more than the limit of " +
                                                        std::to_string(kMaxSceneFileBytes));
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) return Status::error(ErrorCode::NotFound, path + ": read error");
    auto scene = parse_scene(text.str(), path);
    if (scene) {
      // Camera and vision files are named relative to the scene file.
      const std::filesystem::path dir = std::filesystem::path(path).parent_path();
      for (sim::CameraDesc& cam : scene->cameras) {
        for (std::string* file : {&cam.camera_file, &cam.vision_config}) {
          if (!file->empty() && std::filesystem::path(*file).is_relative())
            *file = (dir / *file).lexically_normal().string();
        }
      }
    }
    return scene;
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::InvalidScene, path + ": internal error: " + e.what());
  } catch (...) {
    return Status::error(ErrorCode::InvalidScene, path + ": internal error");
  }
}

}  // namespace throng::scene
