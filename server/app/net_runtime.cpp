#include "net_runtime.hpp"

#include <spdlog/fmt/fmt.h>

namespace throng::app {

void add_net_options(CLI::App& app, NetOptions& o) {
  app.add_flag("!--no-net", o.enabled, "Run without the network (no TCP/UDP port)");
  app.add_option("--port", o.port, "TCP and UDP port (0: any free port, logged at start)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--bind", o.bind, "Address to listen on (0.0.0.0: every IPv4 interface)")
      ->capture_default_str();
  app.add_option("--snapshot-rate", o.snapshot_rate,
                 "Snapshots per second to each client; must divide the tick rate")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--budget-kbps", o.budget_kbps, "Bandwidth budget per client, kbit/s")
      ->check(CLI::Range(8, 10'000'000))
      ->capture_default_str();
  app.add_flag("--encrypt", o.encrypt, "Seal snapshots (ChaCha20-Poly1305) instead of plain");
  app.add_option("--operator-secret", o.operator_secret,
                 "Shared secret operators must present (empty: no operators)")
      ->envname("THRONG_OPERATOR_SECRET");
  app.add_option("--vision-secret", o.vision_secret,
                 "Shared secret remote vision processes (throng-vision) must present (empty: "
                 "none accepted)")
      ->envname("THRONG_VISION_SECRET");
  app.add_option("--max-clients", o.max_clients, "Connected clients at most")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  app.add_option("--max-ws-clients", o.max_ws_clients,
                 "WebSocket spectators (on --http's /ws) at most, of --max-clients (0: none)")
      ->check(CLI::Range(0, 1'000'000))
      ->capture_default_str();
  app.add_option("--http-allow-origin", o.http_allow_origins,
                 "Web page origins (scheme://host[:port], comma-separated; * for any) that may "
                 "open /ws besides the server's own page")
      ->delimiter(',');
}

sim::Result<std::unique_ptr<Net>> start_net(const sim::SceneDesc& scene,
                                            const protocol::SceneInfo& info, const NetOptions& o) {
  net::ServerConfig config;
  config.bind_address = o.bind;
  config.port = o.port;
  config.max_clients = o.max_clients;
  config.max_ws_clients = o.max_ws_clients;
  config.ws_allowed_origins = o.http_allow_origins;
  config.snapshot_rate = o.snapshot_rate;
  config.budget_bps = o.budget_kbps * 1000;
  config.encrypt = o.encrypt;
  config.operator_secret = o.operator_secret;
  config.vision_secret = o.vision_secret;
  const auto quant = net::quantization_for(scene);
  auto server = net::Server::start(config, info, quant);
  if (!server) return server.error();
  auto out = std::make_unique<Net>();
  out->server = std::move(*server);
  out->ticks_per_snapshot = quant.tick_rate / o.snapshot_rate;
  return out;
}

std::string net_status(const net::Counters& now, const net::Counters& before, double seconds) {
  const double s = seconds > 0 ? seconds : 1.0;
  const double kbps = static_cast<double>(now.bytes_out - before.bytes_out) * 8.0 / 1000.0 / s;
  const uint64_t ticks = now.snapshot_ticks - before.snapshot_ticks;
  const double per_tick_ms =
      ticks > 0 ? (now.snapshot_tick_ms - before.snapshot_tick_ms) / static_cast<double>(ticks)
                : 0.0;
  std::string text = fmt::format(
      "clients {} (streaming {}) | out {:.1f} kbit/s | encodes {}, cache hits {} | net {:.2f} "
      "ms/snapshot",
      now.clients, now.streaming, kbps, now.encodes - before.encodes,
      now.encode_cache_hits - before.encode_cache_hits, per_tick_ms);
  const uint64_t views = now.per_client_views - before.per_client_views;
  const uint64_t skips = now.budget_skips - before.budget_skips;
  const uint64_t fulls = now.full_snapshots - before.full_snapshots;
  const uint64_t deferred = now.views_deferred - before.views_deferred;
  if (views + skips + fulls + deferred > 0) {
    text += fmt::format(" | full {}, own views {} (deferred {}), budget skips {}", fulls, views,
                        deferred, skips);
  }
  std::string drops;
  for (size_t i = 0; i < now.drops.size(); ++i) {
    if (now.drops[i] == 0) continue;
    drops +=
        fmt::format(" {} {}", protocol::drop_name(static_cast<protocol::Drop>(i)), now.drops[i]);
  }
  if (now.send_drops > 0) drops += fmt::format(" send {}", now.send_drops);
  if (now.slow_disconnects > 0) drops += fmt::format(" slow_reader {}", now.slow_disconnects);
  if (!drops.empty()) text += " | drops" + drops;
  return text;
}

}  // namespace throng::app
