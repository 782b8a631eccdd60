#pragma once
// A walled 40 m x 30 m yard where agents shuttle between two goals, a loopback server for it,
// and finding an agent in a View: what the server-side integration tests share.

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>

#include "support/scene_builder.hpp"
#include "throng/net/server.hpp"
#include "throng/net/world_bridge.hpp"

namespace throng::test {

inline sim::SceneDesc walking_scene(uint32_t agents, const std::string& name = "bridge test") {
  sim::SceneDesc s = walled_scene(name, {{0, 0}, {40, 30}});
  s.goals.push_back({"west", Area::make_rect({1, 1}, {5, 29}), std::nullopt});
  s.goals.push_back({"east", Area::make_rect({35, 1}, {39, 29}), std::nullopt});
  s.plans.push_back(make_plan("shuttle", {0, 1}));
  s.spawners.push_back(make_spawner("middle", Area::make_rect({10, 5}, {30, 25}), agents));
  return s;
}

// On 127.0.0.1, any free port; null (and a test failure) if it cannot start.
inline std::unique_ptr<net::Server> start_server(const sim::SceneDesc& scene,
                                                 net::ServerConfig config = {}) {
  config.bind_address = "127.0.0.1";
  config.port = 0;
  auto s = net::Server::start(config, net::describe_scene(scene), net::quantization_for(scene));
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? std::move(*s) : nullptr;
}

inline const protocol::AgentState* find(const protocol::View& v, uint32_t id) {
  for (const auto& a : v.agents) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

}  // namespace throng::test
