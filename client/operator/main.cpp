// throng-operator: one operator's command to a running throng-server, for scripts, installers
// and people at a terminal (docs/game.md, "Operators"):
//
//   throng-operator --server HOST:PORT [--secret S | env THRONG_OPERATOR_SECRET]
//                   [--timeout-s S] [--name N] OP [ARGS]
//
//   OP: pause | resume | reset | set-mode MODE | relearn-background [CAMERA]
//       | spawn COUNT X Y [RADIUS] | despawn WIRE_ID | despawn-area X Y RADIUS
//       | kick SESSION | set-force NAME VALUE | move-zone NAME X Y
//
// It connects as an operator, sends the command once, waits for its OperatorResult (SPEC.md
// §3.7) and prints the result's message on stdout; logs go to stderr. Every wait is bounded
// by --timeout-s, the connection included: a script never hangs on a server that is gone, or
// on one too old to answer a command it does not know (SPEC.md §10).
//
// Exit codes: 0 done, 1 refused (the message says why), 2 bad --server, 3 cannot connect (or
// the connection ended before the answer), 4 the server refused the operator (credentials,
// protocol version, full), 5 no answer within --timeout-s, 6 unexpected error; bad command
// lines exit with CLI11's codes.

#include <chrono>
#include <cstdint>
#include <exception>
#include <iostream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "throng/client/address.hpp"
#include "throng/client/io_thread.hpp"
#include "throng/client/session.hpp"
#include "throng/protocol/operator_names.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using throng::protocol::OperatorCommand;
using throng::protocol::OperatorOp;

constexpr int kExitDone = 0;
constexpr int kExitRefused = 1;
constexpr int kExitBadServer = 2;
constexpr int kExitNoConnection = 3;
constexpr int kExitNotAdmitted = 4;
constexpr int kExitTimeout = 5;
constexpr int kExitUnexpected = 6;

constexpr uint32_t kRequestId = 1;

struct Options {
  std::string server;
  std::string secret;
  std::string name = "throng-operator";
  double timeout_s = 5.0;
  std::string log_level = "warn";
  OperatorCommand command;
  // Wire and session ids are u32 (session ids random over all of them), carried in the i32
  // arg as the server reads it back: parsed as i32, every id from 2^31 on would be refused.
  uint32_t id = 0;
};

// Each op is a subcommand named as the server logs it (operator_op_name), with the fields it
// names (SPEC.md §3.6) as positional arguments.
CLI::App* add_op(CLI::App& app, Options& o, OperatorOp op, const std::string& what) {
  const std::string name(throng::protocol::operator_op_name(op));
  CLI::App* sub = app.add_subcommand(name, what);
  sub->callback([&o, op] {
    o.command.op = op;
    if (op == OperatorOp::DespawnAgent || op == OperatorOp::KickClient)
      o.command.arg = static_cast<int32_t>(o.id);
  });
  return sub;
}

void add_ops(CLI::App& app, Options& o) {
  OperatorCommand& c = o.command;
  add_op(app, o, OperatorOp::Pause, "Pause the world (wire ticks go on)");
  add_op(app, o, OperatorOp::Resume, "Resume a paused world");
  add_op(app, o, OperatorOp::Reset, "Rebuild the world from the scene");
  add_op(app, o, OperatorOp::SetMode, "Change the game mode")
      ->add_option("MODE", c.text, "installation, herding or evacuation")
      ->required();
  add_op(app, o, OperatorOp::RelearnBackground,
         "Restart a camera's background training (the floor changed: a stage set, lights)")
      ->add_option("CAMERA", c.text, "The camera's name (default: every camera)");
  CLI::App* spawn = add_op(app, o, OperatorOp::SpawnAgents, "Spawn virtual agents in a disc");
  spawn->add_option("COUNT", c.arg, "How many (1..1000)")->required();
  spawn->add_option("X", c.x, "Centre, m")->required();
  spawn->add_option("Y", c.y, "Centre, m")->required();
  spawn->add_option("RADIUS", c.radius, "m (default: about 2 agents per m²)");
  CLI::App* despawn = add_op(app, o, OperatorOp::DespawnAgent, "Remove one virtual agent");
  despawn->add_option("WIRE_ID", o.id, "Its id on the wire")->required();
  CLI::App* area = add_op(app, o, OperatorOp::DespawnArea, "Remove the virtual agents in a disc");
  area->add_option("X", c.x, "Centre, m")->required();
  area->add_option("Y", c.y, "Centre, m")->required();
  area->add_option("RADIUS", c.radius, "m")->required();
  CLI::App* kick = add_op(app, o, OperatorOp::KickClient, "Disconnect a client");
  kick->add_option("SESSION", o.id, "Its session id")->required();
  CLI::App* force = add_op(app, o, OperatorOp::SetForceParam, "Set a force parameter live");
  force->add_option("NAME", c.text, "As in the scene's \"forces\" section")->required();
  force->add_option("VALUE", c.value, "Its new value")->required();
  CLI::App* zone = add_op(app, o, OperatorOp::MoveZone, "Move a herding zone");
  zone->add_option("NAME", c.text, "The zone's name")->required();
  zone->add_option("X", c.x, "Its new centre, m")->required();
  zone->add_option("Y", c.y, "Its new centre, m")->required();
  app.require_subcommand(1);
}

int run(const Options& o) {
  throng::client::ClientConfig cfg;
  if (!throng::client::split_host_port(o.server, cfg.host, cfg.port)) {
    spdlog::error("--server: expected HOST:PORT (or [IPv6]:PORT), got '{}'", o.server);
    return kExitBadServer;
  }
  cfg.role = throng::protocol::Role::Operator;
  cfg.name = o.name;
  cfg.credentials = o.secret;
  cfg.decode = false;  // an operator watches nothing: headers only, acked
  cfg.interpolate = false;
  cfg.reconnect = false;  // one try: the timeout is the caller's

  // Declared before the Session, so destroyed after it: its teardown (Bye) still goes out.
  throng::client::IoThread io(std::chrono::seconds(1));
  throng::client::Session session(io.context(), cfg);
  std::mutex mutex;
  std::optional<throng::protocol::OperatorResult> answer;
  session.on_operator_result = [&](const throng::protocol::OperatorResult& r) {
    if (r.request_id != kRequestId) return;
    const std::lock_guard lock(mutex);
    answer = r;
  };
  session.start();

  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(o.timeout_s));
  bool sent = false;
  for (;;) {
    {
      const std::lock_guard lock(mutex);
      if (answer) break;
    }
    const auto state = session.state();
    if (state == throng::client::ConnectionState::Rejected) {
      spdlog::error("the server at {} refused the operator: {}", o.server, session.reason());
      return kExitNotAdmitted;
    }
    if (state == throng::client::ConnectionState::Stopped) {
      spdlog::error("{} {}: {}", sent ? "no answer from" : "cannot connect to", o.server,
                    session.reason());
      return kExitNoConnection;
    }
    if (!sent && session.welcome()) {
      OperatorCommand c = o.command;
      c.request_id = kRequestId;
      session.send_operator_command(c);
      sent = true;
    }
    if (Clock::now() >= deadline) {
      if (!sent) {
        spdlog::error("cannot connect to {} within {} s: {}", o.server, o.timeout_s,
                      session.reason());
        return kExitNoConnection;
      }
      spdlog::error("no answer from {} within {} s", o.server, o.timeout_s);
      return kExitTimeout;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  session.stop();
  const std::lock_guard lock(mutex);
  std::cout << answer->message << std::endl;
  return answer->ok ? kExitDone : kExitRefused;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Throng operator: sends one command to a throng-server and prints its answer"};
  Options o;
  app.add_option("--server", o.server, "The server's control channel, HOST:PORT")->required();
  app.add_option("--secret", o.secret, "The server's operator secret (its --operator-secret)")
      ->envname("THRONG_OPERATOR_SECRET");
  app.add_option("--timeout-s", o.timeout_s,
                 "Give up after this many seconds: connecting and the answer together")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--name", o.name, "Name shown in the server's log")->capture_default_str();
  app.add_option("--log-level", o.log_level, "Log level")
      ->transform(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"},
                                CLI::ignore_case))
      ->capture_default_str();
  add_ops(app, o);
  CLI11_PARSE(app, argc, argv);

  try {
    spdlog::set_default_logger(spdlog::stderr_color_mt("throng-operator"));
    spdlog::set_level(spdlog::level::from_str(o.log_level));
    return run(o);
  } catch (const std::exception& e) {
    spdlog::critical("unexpected error: {}", e.what());
    return kExitUnexpected;
  }
}
