#pragma once
// The browser spectator on throng-server's HTTP port (docs/spectator.md, protocol/SPEC.md §11):
// the page's files as embedded by client/web (throng::web_assets) and, when the network runs,
// the WebSocket at /ws, whose connections go to the net::Server as spectator sessions.
//
// Wiring (main.cpp), with the metrics' routes on the same server:
//   metrics.start_http(options.http, [&](throng::ops::HttpServer& http) {
//     return throng::app::add_spectator_routes(http, net ? net->server.get() : nullptr);
//   });
// The net::Server must outlive the HTTP server (main.cpp declares it first).

#include "throng/net/server.hpp"
#include "throng/ops/http_server.hpp"
#include "throng/sim/status.hpp"

namespace throng::app {

inline constexpr const char* kSpectatorSocketPath = "/ws";

// Every web asset at its path; /ws when `server` is not null (--no-net: the page loads and
// says it cannot connect).
sim::Status add_spectator_routes(ops::HttpServer& http, net::Server* server);

}  // namespace throng::app
