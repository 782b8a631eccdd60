#pragma once
// The server executable's network side: its command-line flags, starting the network layer
// for a loaded world, and the network figures of the status line.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "throng/net/server.hpp"
#include "throng/net/world_bridge.hpp"
#include "throng/sim/scene.hpp"

namespace throng::app {

struct NetOptions {
  bool enabled = true;  // --no-net turns it off
  uint16_t port = 7777;
  std::string bind = "127.0.0.1";
  uint16_t snapshot_rate = 30;
  uint32_t budget_kbps = 2000;
  bool encrypt = false;
  std::string operator_secret;  // also THRONG_OPERATOR_SECRET
  std::string vision_secret;    // also THRONG_VISION_SECRET; empty: no remote vision
  uint32_t max_clients = 2000;
  uint32_t max_ws_clients = 256;                // WebSocket spectators, of max_clients
  std::vector<std::string> http_allow_origins;  // pages of these origins may open /ws
};

void add_net_options(CLI::App& app, NetOptions& options);

// The running network layer (the director owns the bridge from the world to it).
struct Net {
  std::unique_ptr<net::Server> server;
  uint32_t ticks_per_snapshot = 1;
};

// Binds and starts; the error names the address and the reason.
// `info` is what Welcome tells clients about the scene (the director's scene_info()).
sim::Result<std::unique_ptr<Net>> start_net(const sim::SceneDesc& scene,
                                            const protocol::SceneInfo& info,
                                            const NetOptions& options);

// "clients 3 (streaming 3) | out 1234.5 kbit/s | encodes 30, cache hits 60 | net 0.42 ms/snapshot
// | drops bad_mac 2"
// over the interval between two counter readings `seconds` apart.
std::string net_status(const net::Counters& now, const net::Counters& before, double seconds);

}  // namespace throng::app
