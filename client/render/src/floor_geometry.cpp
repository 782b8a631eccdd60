#include "floor_geometry.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "palette.hpp"
#include "throng/render/camera.hpp"

namespace throng::render {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

constexpr int kMaxGridLines = 1024;  // per axis; a guard, the spacing keeps far fewer

// Grid spacing: the smallest of 1, 5, 10, 50, 100... m at least 24 px apart.
float grid_spacing(float px_per_m) {
  float spacing = 1;
  for (int i = 0; spacing * px_per_m < 24.0f && i < 12; ++i) spacing *= (i % 2 == 0) ? 5.0f : 2.0f;
  return spacing;
}

}  // namespace

ZoneKind zone_kind(const std::string& name) {
  const std::string n = lower(name);
  if (n.rfind("capture:", 0) == 0) return ZoneKind::Capture;
  if (n.rfind("exit", 0) == 0 || (n.size() >= 4 && n.compare(n.size() - 4, 4, "exit") == 0))
    return ZoneKind::Exit;
  return ZoneKind::Goal;
}

uint32_t zone_colour(ZoneKind kind) {
  switch (kind) {
    case ZoneKind::Capture:
      return palette::kZoneCapture;
    case ZoneKind::Exit:
      return palette::kZoneExit;
    case ZoneKind::Goal:
      break;
  }
  return palette::kZoneGoal;
}

void build_floor(const FloorPlan& plan, const View2D& view, ShapeMesh& mesh) {
  const float px = 1.0f / view.px_per_m;  // one pixel in metres
  const bool has_bounds = plan.max_x > plan.min_x && plan.max_y > plan.min_y;
  if (has_bounds) {
    mesh.rect(plan.min_x, plan.min_y, plan.max_x, plan.max_y, rgba_of(palette::kFloor));
    mesh.end_opaque();  // the mesh starts empty (build_floor's contract): only the floor
    // Grid lines only where the bounds and the view overlap: their count stays near the
    // framebuffer's size / 24 px whatever the zoom.
    const WorldRect seen = visible_rect(view);
    const float x0 = std::max(plan.min_x, seen.min_x), x1 = std::min(plan.max_x, seen.max_x);
    const float y0 = std::max(plan.min_y, seen.min_y), y1 = std::min(plan.max_y, seen.max_y);
    const float step = grid_spacing(view.px_per_m);
    const uint32_t grid = rgba_of(palette::kGrid);
    if (x0 < x1 && y0 < y1) {
      const float gx = std::ceil((x0 - plan.min_x) / step) * step + plan.min_x;
      const float gy = std::ceil((y0 - plan.min_y) / step) * step + plan.min_y;
      for (int i = 0; i < kMaxGridLines && gx + static_cast<float>(i) * step < x1; ++i) {
        const float x = gx + static_cast<float>(i) * step;
        mesh.line(x, y0, x, y1, px, grid, false);
      }
      for (int i = 0; i < kMaxGridLines && gy + static_cast<float>(i) * step < y1; ++i) {
        const float y = gy + static_cast<float>(i) * step;
        mesh.line(x0, y, x1, y, px, grid, false);
      }
    }
  }
  for (const FloorPlan::Zone& z : plan.zones) {
    if (!(z.max_x > z.min_x && z.max_y > z.min_y)) continue;
    const uint32_t c = zone_colour(zone_kind(z.name));
    mesh.rect(z.min_x, z.min_y, z.max_x, z.max_y, rgba_of(c, 0.16f));
    mesh.frame(z.min_x, z.min_y, z.max_x, z.max_y, 2 * px, rgba_of(c, 0.85f));
  }
  const float wall = std::max(0.15f, 3 * px);
  for (const FloorPlan::Wall& w : plan.walls)
    mesh.line(w.ax, w.ay, w.bx, w.by, wall, rgba_of(palette::kWall), true);
  if (has_bounds) {
    const float b = 2 * px;
    mesh.frame(plan.min_x - b, plan.min_y - b, plan.max_x + b, plan.max_y + b, b,
               rgba_of(palette::kBounds));
  }
}

}  // namespace throng::render
