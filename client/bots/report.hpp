#pragma once
// What a bots run measured, and its two renderings: one JSON object (for scripts; the key names
// are an interface, see docs/bots.md) and a short text report for people.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "throng/client/session.hpp"
#include "throng/protocol/control.hpp"

namespace throng::bots {

// One client at the end of the run.
struct ClientResult {
  bool player = false;
  bool verified = false;   // decoded every agent and checked the views
  bool connected = false;  // ever streamed
  double streaming_s = 0;  // from its first snapshot to the end of the run
  client::ConnectionState state = client::ConnectionState::Idle;
  std::string reason;
  bool has_leader = false;
  client::ClientStats stats;
};

struct ServerWindow {  // ServerStats seen during the run
  std::optional<protocol::ServerStats> first, latest;
};

nlohmann::json make_report(const std::vector<ClientResult>& clients, std::vector<float>& ages_ms,
                           const ServerWindow& server, double run_seconds);

std::string format_text(const nlohmann::json& report);

// Nearest-rank percentile (p in [0, 100]) of `v` (reordered); 0 when empty.
double percentile(std::vector<float>& v, double p);

}  // namespace throng::bots
