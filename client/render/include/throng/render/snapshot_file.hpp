#pragma once
// A saved frame as a JSON file (docs/render.md, "Snapshot file"): the floor plan, the agents,
// the tick and the game mode. throng-client writes one with --save-snapshot and renders one
// with --snapshot; tests compare it with the server.

#include <cstdint>
#include <string>
#include <vector>

#include "throng/render/frame.hpp"

namespace throng::render {

struct SnapshotFile {
  FloorPlan plan;
  std::vector<AgentInstance> agents;
  uint32_t tick = 0;
  std::string mode;
};

// Limits a file is checked against when read (a damaged or hostile file is refused before it
// can ask for absurd memory).
// 1M agents take ~45 MB; parsing holds the whole document in memory (several times the file)
inline constexpr std::size_t kSnapshotMaxBytes = 64u << 20;   // 64 MiB
inline constexpr std::size_t kSnapshotMaxAgents = 1'000'000;  // as many as the server allows
inline constexpr std::size_t kSnapshotMaxWalls = 100'000;
inline constexpr std::size_t kSnapshotMaxZones = 10'000;
inline constexpr std::size_t kSnapshotMaxTeams = 255;
inline constexpr std::size_t kSnapshotMaxName = 1024;  // bytes of any name or mode

// Throws RenderError naming the path and what is wrong ("snapshot file x.json: agents[3][1]:
// not a finite number"): missing or unreadable file, not JSON, wrong format or version, wrong
// types, values out of range, counts over the limits above.
SnapshotFile read_snapshot_file(const std::string& path);
// Throws RenderError naming the path and why (cannot create, write failed).
void write_snapshot_file(const std::string& path, const SnapshotFile& snapshot);

}  // namespace throng::render
