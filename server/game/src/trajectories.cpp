#include "throng/game/trajectories.hpp"

#include <cerrno>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "throng/game/director.hpp"

namespace throng::game {

sim::Result<std::unique_ptr<TrajectoryWriter>> TrajectoryWriter::create(const std::string& path) {
  std::unique_ptr<TrajectoryWriter> w(new TrajectoryWriter());
  w->path_ = path;
  w->out_.open(path, std::ios::trunc);
  if (!w->out_) {
    return sim::Status::error(sim::ErrorCode::NotFound, "cannot create trajectory file " + path +
                                                            ": " + std::strerror(errno));
  }
  w->out_ << "tick,time_s,id,kind,team,leader,x,y,vx,vy\n";
  return w;
}

void TrajectoryWriter::write(Director& director) {
  if (failed_) return;
  const sim::World& world = director.world();
  const auto px = world.pos_x(), py = world.pos_y(), vx = world.vel_x(), vy = world.vel_y();
  const auto kinds = world.kinds();
  const auto groups = world.groups();
  std::string rows;
  rows.reserve(world.size() * 48);
  for (size_t i = 0; i < world.size(); ++i) {
    const sim::AgentId id = world.id_at(i);
    const char* kind = "virtual";
    if (kinds[i] == sim::AgentKind::Tracked) kind = "tracked";
    if (kinds[i] == sim::AgentKind::Remote) kind = "remote";
    if (director.fusion().is_ghost(id)) kind = "ghost";
    const uint8_t team = director.teams().team_of(id).value_or(0);
    const auto leader = world.group_leader(groups[i]);
    fmt::format_to(std::back_inserter(rows), "{},{:.4f},{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f}\n",
                   director.wire_tick(), world.time(), director.bridge().wire_id(id), kind, team,
                   leader && *leader == id ? 1 : 0, px[i], py[i], vx[i], vy[i]);
  }
  out_ << rows;
  rows_ += world.size();
  if (!out_) {
    failed_ = true;
    spdlog::error("trajectory file {}: write failed; no more rows", path_);
  }
}

}  // namespace throng::game
