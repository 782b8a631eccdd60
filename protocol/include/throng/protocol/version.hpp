#pragma once
#include <cstddef>
#include <cstdint>

namespace throng::protocol {

// Bumped on any change to SPEC.md that an old peer would misread. A Hello with another version
// gets a Reject naming both versions.
inline constexpr uint16_t kProtocolVersion = 2;

inline constexpr size_t kMaxDatagramBytes = 1200;     // every UDP datagram, both directions
inline constexpr size_t kMaxFrameBytes = 256 * 1024;  // TCP frame cap (length prefix excluded)
inline constexpr size_t kMaxNameBytes = 64;
inline constexpr size_t kMaxCredentialBytes = 128;
inline constexpr size_t kMaxTextBytes = 1024;
inline constexpr size_t kMaxTracks = 1024;  // tracks in one TrackSet

}  // namespace throng::protocol
