// throng-client's command line: the two forms scripts rely on parse, the checks across options
// refuse what cannot work, HOST:PORT splits..

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "errors.hpp"
#include "options.hpp"
#include "throng/client/address.hpp"

namespace {

using throng::client_app::AppError;
using throng::client_app::Display;
using throng::client_app::ExitCode;
using throng::client_app::Options;
using throng::client_app::Role;

// Parses like main(): CLI11 first, then finish_options. Throws CLI::ParseError or AppError.
Options parse(std::vector<std::string> args) {
  CLI::App app;
  Options o;
  throng::client_app::add_options(app, o);
  std::vector<const char*> argv{"throng-client"};
  for (auto& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  throng::client_app::finish_options(o);
  return o;
}

ExitCode code_of(std::vector<std::string> args) {
  try {
    parse(std::move(args));
  } catch (const AppError& e) {
    return e.code();
  } catch (const CLI::ParseError&) {
    return ExitCode::BadOptions;
  }
  return ExitCode::Ok;
}

TEST(ClientAppOptions, TheRecordingFormParses) {
  const auto o = parse({"--server", "10.0.0.5:7000", "--headless", "--seconds", "20", "--png",
                        "out/demo.png", "--video", "out/demo.mp4"});
  EXPECT_EQ(o.display, Display::Headless);
  EXPECT_EQ(o.host, "10.0.0.5");
  EXPECT_EQ(o.port, 7000);
  EXPECT_DOUBLE_EQ(o.seconds, 20);
  EXPECT_EQ(o.png, "out/demo.png");
  EXPECT_EQ(o.video, "out/demo.mp4");
  EXPECT_DOUBLE_EQ(o.fps, 30);
  EXPECT_EQ(o.width, 1280);
  EXPECT_EQ(o.height, 720);
  EXPECT_FALSE(o.from_snapshot());
  EXPECT_EQ(o.png_width, 1280);  // the PNG at the framebuffer's size unless asked
  EXPECT_EQ(o.png_height, 720);
  const auto big = parse({"--headless", "--width", "640", "--height", "360", "--png-width", "1920",
                          "--png-height", "1080"});
  EXPECT_EQ(big.png_width, 1920);
  EXPECT_EQ(big.png_height, 1080);
}

TEST(ClientAppOptions, TheSnapshotFormParses) {
  const auto o = parse({"--snapshot", "s.json", "--headless", "--png", "s.png"});
  EXPECT_TRUE(o.from_snapshot());
  EXPECT_EQ(o.display, Display::Headless);
  EXPECT_EQ(o.port, 0);  // no network: --server is not looked at
}

TEST(ClientAppOptions, DefaultsAndTheRest) {
  const auto o = parse({"--headless", "--role", "PLAYER", "--no-hud", "--trails", "--follow",
                        "--fps", "25", "--width", "640", "--height", "360", "--name", "x"});
  EXPECT_EQ(o.role, Role::Player);
  EXPECT_FALSE(o.hud);
  EXPECT_TRUE(o.trails);
  EXPECT_TRUE(o.follow);
  EXPECT_DOUBLE_EQ(o.fps, 25);
  EXPECT_EQ(o.width, 640);
  EXPECT_EQ(o.name, "x");
  EXPECT_EQ(o.port, 7777);
  EXPECT_DOUBLE_EQ(o.seconds, throng::client_app::kDefaultHeadlessSeconds);
  // Without --headless a window opens, and runs until closed.
  const auto w = parse({});
  EXPECT_EQ(w.display, Display::Window);
  EXPECT_DOUBLE_EQ(w.seconds, 0);
}

TEST(ClientAppOptions, ImpossibleCombinationsAreBadOptions) {
  EXPECT_EQ(code_of({"--headless", "--window"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--snapshot", "s.json", "--headless"}), ExitCode::BadOptions);  // no --png
  EXPECT_EQ(code_of({"--snapshot", "s.json", "--headless", "--png", "a", "--video", "b"}),
            ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--window", "--video", "v.mp4"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--window", "--png", "p.png"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--server", "nohost"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--fps", "0"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--width", "10"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--png-width", "8"}), ExitCode::BadOptions);
  // H.264 needs even sizes: refused up front rather than failing in the encoder.
  EXPECT_EQ(code_of({"--headless", "--width", "321", "--video", "v.mp4"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--width", "321", "--png", "p.png"}), ExitCode::Ok);
  EXPECT_EQ(code_of({"--headless", "--role", "operator"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--frobnicate"}), ExitCode::BadOptions);
  EXPECT_EQ(code_of({"--headless", "--seconds", "3"}), ExitCode::Ok);
}

TEST(ClientAppOptions, HostPortSplits) {
  std::string host;
  uint16_t port = 0;
  EXPECT_TRUE(throng::client::split_host_port("localhost:1", host, port));
  EXPECT_EQ(host, "localhost");
  EXPECT_EQ(port, 1);
  EXPECT_TRUE(throng::client::split_host_port("[::1]:7777", host, port));
  EXPECT_EQ(host, "::1");
  EXPECT_EQ(port, 7777);
  for (const char* bad : {"", ":1", "h:", "h:0", "h:65536", "h:1x", "::1:7", "[::1]7", "[::1]:"}) {
    EXPECT_FALSE(throng::client::split_host_port(bad, host, port)) << bad;
  }
}

}  // namespace
