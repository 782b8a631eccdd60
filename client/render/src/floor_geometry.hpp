#pragma once
// The floor plan as triangles for the shape pass: the floor inside the bounds, a grid, zones,
// walls and the bounds' outline. Line widths are in metres with a minimum in pixels, so the
// plan reads at any zoom. Zone names are drawn as text by the HUD pass (zone_label_colour).

#include "shape_pass.hpp"
#include "throng/render/frame.hpp"

namespace throng::render {

enum class ZoneKind { Capture, Exit, Goal };
// "capture: NAME" is a herding pen; a name starting or ending with "exit" is an exit.
ZoneKind zone_kind(const std::string& name);
uint32_t zone_colour(ZoneKind kind);  // 0xRRGGBB

// Into an empty mesh (the floor rectangle is its opaque part, ShapeMesh::end_opaque).
void build_floor(const FloorPlan& plan, const View2D& view, ShapeMesh& mesh);

}  // namespace throng::render
