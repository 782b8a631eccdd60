#pragma once
// The look, in one place (docs/render.md lists it). Tracked people red and the virtual crowd
// grey as in the seed paper's Figure 15, on a dark slate floor so both stand out; team rings
// use the server's palette (Okabe-Ito: colour-blind safe), so the agent fills keep clear of it.

#include <cstdint>

namespace throng::render::palette {

struct Rgb {
  float r, g, b;
};
constexpr Rgb from_hex(uint32_t rgb) {
  return {static_cast<float>((rgb >> 16) & 0xFF) / 255.0f,
          static_cast<float>((rgb >> 8) & 0xFF) / 255.0f, static_cast<float>(rgb & 0xFF) / 255.0f};
}

constexpr uint32_t kBackground = 0x0E1014;   // outside the bounds
constexpr uint32_t kFloor = 0x262B33;        // inside the bounds
constexpr uint32_t kGrid = 0x2F353F;         // grid lines on the floor
constexpr uint32_t kBounds = 0x7A8594;       // the bounds' outline
constexpr uint32_t kWall = 0xD8D2C4;         // walls and obstacles
constexpr uint32_t kZoneCapture = 0x3FBF6A;  // "capture: NAME" herding pens
constexpr uint32_t kZoneExit = 0xF08A24;     // exits
constexpr uint32_t kZoneGoal = 0x4C8DDB;     // goals and anything else

constexpr uint32_t kVirtual = 0x9A9A9A;    // virtual agents: grey
constexpr uint32_t kTracked = 0xE5231B;    // tracked people: red
constexpr uint32_t kGhost = 0xE5231B;      // a ghost: the same red, hollow and dashed
constexpr uint32_t kRemote = 0x7C5CFF;     // remote players: violet fill, dashed outer marker
constexpr uint32_t kMarker = 0xFFFFFF;     // a remote player's outer marker, followed agent
constexpr uint32_t kOwnLeader = 0xFFE14D;  // the player's own leader: a yellow halo
constexpr uint32_t kTrailTracked = 0xE5231B;
constexpr uint32_t kTrailRemote = 0x7C5CFF;

// Disc sizes. Metres, so zooming in shows people at their size; at least kMinRadiusPx so that
// 100k agents on a wall still read as discs.
constexpr float kRadiusM = 0.3f;
constexpr float kMinRadiusPx = 2.5f;

}  // namespace throng::render::palette
