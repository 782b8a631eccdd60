// The snapshot file (docs/render.md): one JSON object, agents as compact arrays so a 100k-agent
// file stays a few MB.
//
//   {"format": "throng-snapshot", "version": 1, "tick": 123, "mode": "installation",
//    "plan": {"name": "plaza", "bounds": {"min": [0, 0], "max": [40, 30]},
//             "walls": [[ax, ay, bx, by], ...],
//             "zones": [{"name": "capture: west pen", "min": [1, 20], "max": [6, 27]}, ...],
//             "teams": [{"id": 1, "name": "Orange", "color": "#E69F00"}, ...]},
//    "agents": [[id, x, y, heading, kind, team, flags, mark], ...]}
//
// Reading checks everything before it is used: the size of the file before parsing, then
// every count, type and range; the first problem is reported with its JSON path.

#include "throng/render/snapshot_file.hpp"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace throng::render {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "throng-snapshot";
constexpr int kVersion = 1;

// A failed check: the JSON path of the bad value and what is wrong with it.
struct Bad {
  std::string where, what;
};

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw Bad{where, what};
}

const json& member(const json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) bad(where, "not an object");
  auto it = obj.find(key);
  if (it == obj.end()) bad(where, std::string("missing \"") + key + "\"");
  return *it;
}

float number(const json& v, const std::string& where) {
  if (!v.is_number()) bad(where, "not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > 1e7) bad(where, "not a finite number within ±1e7");
  return static_cast<float>(d);
}

uint64_t integer(const json& v, const std::string& where, uint64_t max) {
  if (!v.is_number_integer() ||
      (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0))
    bad(where, "not a non-negative integer");
  const uint64_t u = v.get<uint64_t>();
  if (u > max) bad(where, std::to_string(u) + " is over the maximum " + std::to_string(max));
  return u;
}

std::string text(const json& v, const std::string& where) {
  if (!v.is_string()) bad(where, "not a string");
  const auto& s = v.get_ref<const std::string&>();
  if (s.size() > kSnapshotMaxName)
    bad(where, "longer than " + std::to_string(kSnapshotMaxName) + " bytes");
  return s;
}

const json& array(const json& v, const std::string& where, std::size_t max, std::size_t exact = 0) {
  if (!v.is_array()) bad(where, "not an array");
  if (exact != 0 && v.size() != exact)
    bad(where, "has " + std::to_string(v.size()) + " elements, not " + std::to_string(exact));
  if (v.size() > max)
    bad(where, std::to_string(v.size()) + " elements, over the limit " + std::to_string(max));
  return v;
}

void point(const json& v, const std::string& where, float& x, float& y) {
  array(v, where, 2, 2);
  x = number(v[0], where + "[0]");
  y = number(v[1], where + "[1]");
}

uint32_t colour(const json& v, const std::string& where) {
  const std::string s = text(v, where);
  if (s.size() != 7 || s[0] != '#') bad(where, "not a colour \"#RRGGBB\"");
  uint32_t rgb = 0;
  for (std::size_t i = 1; i < 7; ++i) {
    const char c = s[i];
    uint32_t d = 0;
    if (c >= '0' && c <= '9')
      d = static_cast<uint32_t>(c - '0');
    else if (c >= 'a' && c <= 'f')
      d = static_cast<uint32_t>(c - 'a' + 10);
    else if (c >= 'A' && c <= 'F')
      d = static_cast<uint32_t>(c - 'A' + 10);
    else
      bad(where, "not a colour \"#RRGGBB\"");
    rgb = rgb << 4 | d;
  }
  return rgb;
}

FloorPlan read_plan(const json& p) {
  FloorPlan plan;
  plan.name = text(member(p, "name", "plan"), "plan.name");
  const json& bounds = member(p, "bounds", "plan");
  point(member(bounds, "min", "plan.bounds"), "plan.bounds.min", plan.min_x, plan.min_y);
  point(member(bounds, "max", "plan.bounds"), "plan.bounds.max", plan.max_x, plan.max_y);
  if (plan.max_x < plan.min_x || plan.max_y < plan.min_y) bad("plan.bounds", "max below min");
  const json& walls = array(member(p, "walls", "plan"), "plan.walls", kSnapshotMaxWalls);
  plan.walls.reserve(walls.size());
  for (std::size_t i = 0; i < walls.size(); ++i) {
    const std::string at = "plan.walls[" + std::to_string(i) + "]";
    const json& w = array(walls[i], at, 4, 4);
    plan.walls.push_back({number(w[0], at + "[0]"), number(w[1], at + "[1]"),
                          number(w[2], at + "[2]"), number(w[3], at + "[3]")});
  }
  const json& zones = array(member(p, "zones", "plan"), "plan.zones", kSnapshotMaxZones);
  plan.zones.reserve(zones.size());
  for (std::size_t i = 0; i < zones.size(); ++i) {
    const std::string at = "plan.zones[" + std::to_string(i) + "]";
    FloorPlan::Zone z;
    z.name = text(member(zones[i], "name", at), at + ".name");
    point(member(zones[i], "min", at), at + ".min", z.min_x, z.min_y);
    point(member(zones[i], "max", at), at + ".max", z.max_x, z.max_y);
    plan.zones.push_back(std::move(z));
  }
  const json& teams = array(member(p, "teams", "plan"), "plan.teams", kSnapshotMaxTeams);
  for (std::size_t i = 0; i < teams.size(); ++i) {
    const std::string at = "plan.teams[" + std::to_string(i) + "]";
    FloorPlan::Team t;
    t.id = static_cast<uint8_t>(integer(member(teams[i], "id", at), at + ".id", 255));
    if (t.id == 0) bad(at + ".id", "0 (means no team)");
    t.name = text(member(teams[i], "name", at), at + ".name");
    t.color_rgb = colour(member(teams[i], "color", at), at + ".color");
    plan.teams.push_back(std::move(t));
  }
  return plan;
}

SnapshotFile read_json(const json& doc) {
  if (!doc.is_object()) bad("", "not a JSON object");
  if (text(member(doc, "format", ""), "format") != kFormat)
    bad("format", std::string("not \"") + kFormat + "\"");
  const uint64_t version = integer(member(doc, "version", ""), "version", 1u << 20);
  if (version != kVersion) bad("version", std::to_string(version) + " (this build reads 1)");
  SnapshotFile s;
  s.tick = static_cast<uint32_t>(integer(member(doc, "tick", ""), "tick", UINT32_MAX));
  s.mode = text(member(doc, "mode", ""), "mode");
  s.plan = read_plan(member(doc, "plan", ""));
  const json& agents = array(member(doc, "agents", ""), "agents", kSnapshotMaxAgents);
  s.agents.reserve(agents.size());
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const json& a = agents[i];
    if (!a.is_array() || a.size() != 8) {
      const std::string at = "agents[" + std::to_string(i) + "]";
      array(a, at, 8, 8);
    }
    // Paths are built only when a value is bad: 100k agents stay cheap to read.
    auto at = [i](int k) { return "agents[" + std::to_string(i) + "][" + std::to_string(k) + "]"; };
    AgentInstance g;
    auto num = [&](int k) {
      const json& v = a[static_cast<std::size_t>(k)];
      if (v.is_number_float() || v.is_number_integer()) {
        const double d = v.get<double>();
        if (std::isfinite(d) && std::fabs(d) <= 1e7) return static_cast<float>(d);
      }
      return number(v, at(k));  // throws with the path
    };
    auto uint = [&](int k, uint64_t max) {
      const json& v = a[static_cast<std::size_t>(k)];
      if (v.is_number_unsigned() && v.get<uint64_t>() <= max) return v.get<uint64_t>();
      return integer(v, at(k), max);  // throws with the path (or a negative zero's 0)
    };
    g.id = static_cast<uint32_t>(uint(0, UINT32_MAX));
    g.x = num(1);
    g.y = num(2);
    g.heading = num(3);
    g.kind = static_cast<uint8_t>(uint(4, 2));
    g.team = static_cast<uint8_t>(uint(5, 255));
    g.flags = static_cast<uint8_t>(uint(6, 255));
    g.mark = static_cast<uint8_t>(uint(7, 255));
    s.agents.push_back(g);
  }
  return s;
}

// A float as the double nearest its shortest decimal form, so the file says 12.093304 and not
// 12.093303680419922 (a double's digits): read back and narrowed, it is the same float.
double short_of(float f) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, f).ptr;
  double d = f;
  std::from_chars(buf, end, d);  // both locale-free; on failure d stays the float's value
  return d;
}

std::string hex_colour(uint32_t rgb) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%06X", rgb & 0xFFFFFFu);
  return buf;
}

}  // namespace

SnapshotFile read_snapshot_file(const std::string& path) {
  const std::string who = "snapshot file " + path + ": ";
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw RenderError(who + ec.message());
  if (size > kSnapshotMaxBytes)
    throw RenderError(who + std::to_string(size) + " bytes, over the limit " +
                      std::to_string(kSnapshotMaxBytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RenderError(who + "cannot open (" + std::strerror(errno) + ")");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw RenderError(who + "not valid JSON (" + e.what() + ")");
  }
  try {
    return read_json(doc);
  } catch (const Bad& b) {
    throw RenderError(who + (b.where.empty() ? "" : b.where + ": ") + b.what);
  } catch (const json::exception& e) {  // a type the checks above missed: still the file's fault
    throw RenderError(who + e.what());
  }
}

void write_snapshot_file(const std::string& path, const SnapshotFile& snapshot) {
  const FloorPlan& p = snapshot.plan;
  json plan = {{"name", p.name},
               {"bounds",
                {{"min", {short_of(p.min_x), short_of(p.min_y)}},
                 {"max", {short_of(p.max_x), short_of(p.max_y)}}}},
               {"walls", json::array()},
               {"zones", json::array()},
               {"teams", json::array()}};
  for (const auto& w : p.walls)
    plan["walls"].push_back({short_of(w.ax), short_of(w.ay), short_of(w.bx), short_of(w.by)});
  for (const auto& z : p.zones)
    plan["zones"].push_back({{"name", z.name},
                             {"min", {short_of(z.min_x), short_of(z.min_y)}},
                             {"max", {short_of(z.max_x), short_of(z.max_y)}}});
  for (const auto& t : p.teams)
    plan["teams"].push_back({{"id", t.id}, {"name", t.name}, {"color", hex_colour(t.color_rgb)}});
  json agents = json::array();
  for (const AgentInstance& a : snapshot.agents)
    agents.push_back(
        {a.id, short_of(a.x), short_of(a.y), short_of(a.heading), a.kind, a.team, a.flags, a.mark});
  const json doc = {{"format", kFormat},       {"version", kVersion},
                    {"tick", snapshot.tick},   {"mode", snapshot.mode},
                    {"plan", std::move(plan)}, {"agents", std::move(agents)}};
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    throw RenderError("snapshot file " + path + ": cannot create (" + std::strerror(errno) + ")");
  // Names come from the network: bytes that are not UTF-8 are written as U+FFFD, not refused.
  out << doc.dump(-1, ' ', false, json::error_handler_t::replace) << '\n';
  out.flush();
  if (!out) throw RenderError("snapshot file " + path + ": write failed");
}

}  // namespace throng::render
