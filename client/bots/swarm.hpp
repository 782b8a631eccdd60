#pragma once
// Runs the bots: N spectator and M player Sessions spread over one or more io threads, started
// evenly over the ramp, players steered by Wander, for a bounded time; then collects each
// client's figures. The main thread only orchestrates (start, inputs, polling): every socket
// lives on an io thread.

#include <vector>

#include "options.hpp"
#include "report.hpp"

namespace throng::bots {

struct SwarmResult {
  std::vector<ClientResult> clients;
  std::vector<float> ages_ms;
  ServerWindow server;
  double seconds = 0;
};

SwarmResult run_swarm(const Options& options);

}  // namespace throng::bots
