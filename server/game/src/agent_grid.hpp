#pragma once
// A bucket grid of the agents a rule may pick (free virtual agents), built in one pass over the
// world's arrays and then queried per leader or visitor. Building it once per tick costs O(N);
// querying it costs the agents in a few cells, so k leaders cost O(N + k·local) rather than
// O(k·N).
//
// Entries hold ids and positions copied at build time: valid for the tick they were built in
// (the world's dense indices change on spawn, despawn and reorder; ids do not).

#include <cstdint>
#include <functional>
#include <vector>

#include "throng/sim/world.hpp"

namespace throng::game {

class AgentGrid {
public:
  struct Entry {
    sim::AgentId id;
    sim::Vec2 position;
    sim::GroupId group;
  };
  struct Hit {
    float d2;  // squared distance to the query point
    uint32_t entry;
  };

  // Keeps the agents for which keep(dense index) is true. cell: metres (at least 0.5; grown
  // so that the grid has at most 65,536 cells).
  void build(const sim::World& world, float cell, const std::function<bool(size_t)>& keep);
  void clear();

  // Entries within radius of p, nearest first; ties by slot (deterministic).
  void query(sim::Vec2 p, float radius, std::vector<Hit>& out) const;

  [[nodiscard]] const Entry& entry(uint32_t k) const { return entries_[k]; }
  [[nodiscard]] size_t size() const { return entries_.size(); }
  // Still current: same world, same tick, and no agent spawned since (positions only change
  // in a step; new agents would be missing).
  [[nodiscard]] bool built_for(const sim::World& world) const {
    return built_ && &world == world_ && world.tick() == tick_ && world.stats().spawned == spawned_;
  }

private:
  [[nodiscard]] int64_t cell_x(float x) const;
  [[nodiscard]] int64_t cell_y(float y) const;

  std::vector<Entry> entries_;   // sorted by cell (counting sort), dense order within
  std::vector<uint32_t> start_;  // cell c: entries_[start_[c], start_[c + 1])
  sim::Vec2 origin_{0, 0};
  float cell_ = 1.0f;
  int64_t nx_ = 0, ny_ = 0;
  bool built_ = false;
  const sim::World* world_ = nullptr;
  uint64_t tick_ = 0;
  uint64_t spawned_ = 0;
};

}  // namespace throng::game
