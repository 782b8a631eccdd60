#pragma once
#include <cstddef>
#include <cstdint>

namespace throng::protocol {

// Bumped on any change to SPEC.md that an old peer would misread. A Hello with another version
// gets a Reject naming both versions.
inline constexpr uint16_t kProtocolVersion = 1;

inline constexpr size_t kMaxDatagramBytes = 1200;     // every UDP datagram, both directions
inline constexpr size_t kMaxFrameBytes = 256 * 1024;  // TCP frame cap (length prefix excluded)
inline constexpr size_t kMaxNameBytes = 64;
inline constexpr size_t kMaxCredentialBytes = 128;
inline constexpr size_t kMaxTextBytes = 1024;

}  // namespace throng::protocol
