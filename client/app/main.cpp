// throng-client: the render client (docs/client.md).
//
//   throng-client --server HOST:PORT [--window] [--role player]          a window
//   throng-client --server HOST:PORT --headless --seconds S --png FILE [--video FILE]
//   throng-client --snapshot FILE --headless --png OUT                   no network
//
// Connects with the client network library (client/net), draws the interpolated world with
// the renderer (client/render), sends its viewport every frame and, as a player, the stick.
// Logs go to stderr. Exit codes (errors.hpp, docs/client.md): 0 done, 1 unexpected, 2 bad
// command line, 3 no GL context / renderer, 4 bad snapshot file, 5 output not written,
// 6 refused by the server.

#include <exception>
#include <iostream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "client_loop.hpp"
#include "errors.hpp"
#include "options.hpp"

int main(int argc, char** argv) {
  using namespace throng::client_app;
  CLI::App app{"Throng render client"};
  Options o;
  add_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" that exit 0; everything else is a bad command line.
    const int code = app.exit(e);
    return code == 0 ? 0 : static_cast<int>(ExitCode::BadOptions);
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("client"));
  spdlog::set_level(spdlog::level::from_str(o.log_level));
  try {
    finish_options(o);
    install_stop_signals();
    if (o.from_snapshot()) {
      render_snapshot(o);
    } else if (o.display == Display::Headless) {
      run_headless(o);
    } else {
      run_window(o);
    }
    return 0;
  } catch (const AppError& e) {
    spdlog::error("{}", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    spdlog::critical("unexpected error: {}", e.what());
    return static_cast<int>(ExitCode::Unexpected);
  }
}
