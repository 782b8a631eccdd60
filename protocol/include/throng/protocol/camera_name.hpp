#pragma once
// The rule for camera names (SPEC.md §3.10): how operators, logs and metrics tell a floor's
// cameras apart, and how an operator's RelearnBackground (§3.6) finds one. A name travels in
// URLs and on command lines unquoted, so it is URL-safe: 1 … 64 characters of [A-Za-z0-9._-].
// In the protocol library, not the scene loader's: the network checks the names that vision
// processes give by the same rule.

#include <cstddef>
#include <string_view>

#include "throng/protocol/version.hpp"

namespace throng::protocol {

inline constexpr size_t kMaxCameraNameBytes = 64;
static_assert(kMaxCameraNameBytes <= kMaxNameBytes, "a camera name must fit TrackSet's camera");
// For messages that refuse a name.
inline constexpr std::string_view kCameraNameRule =
    "1 to 64 characters of A-Z, a-z, 0-9, '.', '_' and '-'";

[[nodiscard]] bool is_camera_name(std::string_view name);

}  // namespace throng::protocol
