#pragma once
// Scene files (content/scenes/*.json; the format is docs/scenes.md) to throng::sim::SceneDesc.
//
// Both functions check everything the simulator relies on (types, ranges, references by name,
// geometry) and never throw. A bad scene comes back as ErrorCode::InvalidScene with the message
//   "<file>: <JSON pointer>: <what is wrong>"
// e.g. "content/scenes/plaza.json: /spawners/2/area/rect/min: expected an array of 2 numbers
// [x, y], got [1]". JSON syntax errors name the line, column and byte offset as well; the
// whole document is shown as "/". A file that cannot be read is ErrorCode::NotFound.

#include <cstdint>
#include <string>
#include <string_view>

#include "throng/sim/scene.hpp"
#include "throng/sim/status.hpp"

namespace throng::scene {

// Upper bounds on the grids the simulator builds from a scene: navigation fields (one per goal,
// cells of field_resolution) and the neighbour grid (cells of forces.cutoff over the bounds).
inline constexpr uint64_t kMaxFieldCells = uint64_t{1} << 22;
inline constexpr uint64_t kMaxGridCells = uint64_t{1} << 22;
// Largest scene file load_scene_file reads.
inline constexpr uint64_t kMaxSceneFileBytes = uint64_t{64} << 20;

// Reads and parses the scene file at `path`; `path` is the <file> of error messages.
throng::sim::Result<throng::sim::SceneDesc> load_scene_file(const std::string& path);

// Sets one force parameter by its scene-file name ("A", "tau", "sliding_fix" 0/1, ...), with
// the scene file's range checks; NotFound names the parameters there are. (Operators' live
// changes; World::set_force_params applies the result.)
throng::sim::Status set_force_param(throng::sim::ForceParams& params, std::string_view name,
                                    double value);

// Parses a scene from JSON text; `source_name` is the <file> of error messages.
throng::sim::Result<throng::sim::SceneDesc> parse_scene(const std::string& json_text,
                                                        const std::string& source_name);

}  // namespace throng::scene
