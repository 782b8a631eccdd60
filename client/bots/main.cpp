// throng-bots: many clients in one process for load tests (docs/bots.md).
//
//   throng-bots --server HOST:PORT --spectators N --players M --seconds S [--json]
//
// Spectators watch; players steer their leaders with scripted input. A fraction of the clients
// decode every agent and verify the views; the rest read only headers and ack by sequence
// number, so a thousand bots cost little more than the sockets. The report (text, or one JSON
// object with --json) goes to stdout, logs to stderr.
//
// Exit codes: 0 the run completed (whatever the figures), 1 no client ever connected,
// 2 bad server address; bad command lines exit with CLI11's codes.

#include <exception>
#include <iostream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "options.hpp"
#include "report.hpp"
#include "swarm.hpp"
#include "throng/client/address.hpp"

int main(int argc, char** argv) {
  using throng::bots::Options;
  CLI::App app{"Throng load-test bots"};
  Options o;
  app.add_option("--server", o.server, "Server address HOST:PORT")->capture_default_str();
  app.add_option("--spectators", o.spectators, "Spectator clients")
      ->check(CLI::Range(0u, 100000u))
      ->capture_default_str();
  app.add_option("--players", o.players, "Player clients (steer a leader)")
      ->check(CLI::Range(0u, 100000u))
      ->capture_default_str();
  app.add_option("--seconds", o.seconds, "Length of the run, ramp included")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  app.add_option("--ramp-seconds", o.ramp_seconds, "Connections are spread over this")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--verify-fraction", o.verify_fraction,
                 "Fraction of clients that decode and verify every snapshot (at least one)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--threads", o.threads, "io threads")
      ->check(CLI::Range(1u, 256u))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed for inputs and reconnect jitter")->capture_default_str();
  app.add_flag("--json", o.json, "Print the report as one JSON object");
  app.add_option("--log-level", o.log_level, "Log level")
      ->transform(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"},
                                CLI::ignore_case))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  spdlog::set_default_logger(spdlog::stderr_color_mt("bots"));
  spdlog::set_level(spdlog::level::from_str(o.log_level));
  if (!throng::client::split_host_port(o.server, o.host, o.port)) {
    spdlog::error("--server: expected HOST:PORT (or [IPv6]:PORT), got '{}'", o.server);
    return 2;
  }
  try {
    auto run = throng::bots::run_swarm(o);
    const auto report =
        throng::bots::make_report(run.clients, run.ages_ms, run.server, run.seconds);
    if (o.json) {
      std::cout << report.dump() << std::endl;
    } else {
      std::cout << throng::bots::format_text(report);
    }
    if (report.value("connected", 0) == 0) {
      spdlog::error("no client ever connected to {}", o.server);
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    spdlog::critical("unexpected error: {}", e.what());
    return 1;
  }
}
