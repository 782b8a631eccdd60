#pragma once
// Everyone's trajectory (real and virtual) as CSV, for analysis: one row per agent every few
// ticks, from a live session or a replay (docs/game.md, "Trajectories").
//
//   tick,time_s,id,kind,team,leader,x,y,vx,vy
//
// id is the agent's wire id (what clients and operators see); kind is virtual, tracked, ghost
// or remote; team is 0 outside teams; leader is 1 for a group's leader.

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "throng/sim/status.hpp"

namespace throng::game {

class Director;

class TrajectoryWriter {
public:
  static sim::Result<std::unique_ptr<TrajectoryWriter>> create(const std::string& path);
  void write(Director& director);  // the world now; a write error is logged once
  [[nodiscard]] uint64_t rows() const { return rows_; }

private:
  TrajectoryWriter() = default;
  std::ofstream out_;
  std::string path_;
  uint64_t rows_ = 0;
  bool failed_ = false;
};

}  // namespace throng::game
