#include "camera_commands.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "throng/protocol/operator_names.hpp"

namespace throng::app {

namespace {

std::string listed(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Every camera known now: the server's own, then the vision processes', each name once.
std::vector<std::string> camera_names(const VisionLink* local,
                                      const std::vector<net::VisionCamera>& remote) {
  std::vector<std::string> names;
  const auto add = [&](const std::string& n) {
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  };
  if (local) {
    for (const VisionLink::CameraStatus& cam : local->cameras()) add(cam.name);
  }
  for (const net::VisionCamera& v : remote) add(v.camera);
  return names;
}

protocol::OperatorResult relearn(const protocol::OperatorCommand& c, VisionLink* local,
                                 net::Server* server) {
  const std::vector<net::VisionCamera> remote =
      server ? server->vision_cameras() : std::vector<net::VisionCamera>{};
  const std::vector<std::string> known = camera_names(local, remote);
  protocol::OperatorResult r{c.request_id, false, {}};
  if (c.text.empty()) {
    if (known.empty()) {
      r.message = "no cameras to relearn";
      return r;
    }
    if (local) (void)local->relearn_background({});
    // Once per session: its empty text means every camera it runs.
    std::vector<uint32_t> told;
    for (const net::VisionCamera& v : remote) {
      if (std::find(told.begin(), told.end(), v.session) != told.end()) continue;
      server->send_to_vision(v.session, c);
      told.push_back(v.session);
    }
    r.ok = true;
    r.message = "relearning background of every camera (" + listed(known) + ")";
    return r;
  }
  bool found = local && local->relearn_background(c.text);
  for (const net::VisionCamera& v : remote) {
    if (v.camera != c.text) continue;
    server->send_to_vision(v.session, c);
    found = true;
  }
  r.ok = found;
  r.message = found ? "relearning background of camera " + c.text
                    : "no camera named " + c.text + " (known: " + listed(known) + ")";
  return r;
}

}  // namespace

std::optional<protocol::OperatorResult> camera_command(const net::OperatorRequest& request,
                                                       VisionLink* local, net::Server* server) {
  const protocol::OperatorCommand& c = request.command;
  if (c.op != protocol::OperatorOp::RelearnBackground) return std::nullopt;
  protocol::OperatorResult r = relearn(c, local, server);
  // The show's audit trail, in the director's words for its own commands.
  spdlog::info("operator {} request {}: {} -> {}: {}", request.session, c.request_id,
               protocol::operator_op_name(c.op), r.ok ? "done" : "refused", r.message);
  return r;
}

}  // namespace throng::app
