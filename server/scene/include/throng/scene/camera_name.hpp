#pragma once
// Camera names: how operators, logs and metrics tell a floor's cameras apart, and how an
// operator's command (relearn-background NAME) finds one. A name travels in URLs and on
// command lines unquoted, so it is URL-safe: 1 … 64 characters of [A-Za-z0-9._-]. Unique
// within a scene; stable, so that a script written against it keeps working.

#include <cstddef>
#include <string>
#include <string_view>

namespace throng::scene {

inline constexpr size_t kMaxCameraNameBytes = 64;
// For messages that refuse a name.
inline constexpr std::string_view kCameraNameRule =
    "1 to 64 characters of A-Z, a-z, 0-9, '.', '_' and '-'";

[[nodiscard]] bool is_camera_name(std::string_view name);

// The name of a scene camera that has none: "camera-<index>", its 0-based place in the list.
[[nodiscard]] std::string default_camera_name(size_t index);

// A name made from a source URI, the same for the same URI (a vision process that reconnects
// keeps its camera's name): the URI without credentials (user:password@) or query (?…), every
// run of other characters as one '-', trimmed; a long one cut and marked with a hash of the
// whole URI, so that two long URIs alike at the start stay apart. "camera-0" when nothing is
// left. "v4l2:/dev/video0" → "v4l2-dev-video0", "rtsp://u:p@10.0.0.5:554/s1" →
// "rtsp-10.0.0.5-554-s1".
[[nodiscard]] std::string camera_name_from_uri(std::string_view uri);

}  // namespace throng::scene
