#pragma once
// Camera names (the rule: throng/protocol/camera_name.hpp): unique within a scene; stable, so
// that a script written against one keeps working.

#include <cstddef>
#include <string>
#include <string_view>

#include "throng/protocol/camera_name.hpp"

namespace throng::scene {

using protocol::is_camera_name;
using protocol::kCameraNameRule;
using protocol::kMaxCameraNameBytes;

// The name of a scene camera that has none: "camera-<index>", its 0-based place in the list.
[[nodiscard]] std::string default_camera_name(size_t index);

// A name made from a source URI, the same for the same URI (a vision process that reconnects
// keeps its camera's name): the URI without credentials (user:password@) or query (?…), every
// run of other characters as one '-', trimmed; a long one cut and marked with a hash of what
// is left of the URI, so that two long URIs alike at the start stay apart and no password
// reaches the name even hashed. "camera-0" when nothing is left. "v4l2:/dev/video0" →
// "v4l2-dev-video0", "rtsp://u:p@10.0.0.5:554/s1" → "rtsp-10.0.0.5-554-s1".
[[nodiscard]] std::string camera_name_from_uri(std::string_view uri);

}  // namespace throng::scene
