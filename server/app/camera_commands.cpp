#include "camera_commands.hpp"

#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <spdlog/spdlog.h>

#include "throng/protocol/camera_name.hpp"
#include "throng/protocol/operator_names.hpp"
#include "throng/protocol/version.hpp"

namespace throng::app {

// Every camera fusion takes from a vision process can be named by an operator, and the network
// remembers no more names than that.
static_assert(net::kMaxVisionCameras == RemoteTracks::kMaxRemoteCameras);

namespace {

constexpr std::string_view kEllipsis = "\u2026";

// Names joined by ", " within `budget` bytes; those that do not fit are counted (", … 12
// more") rather than cut off by the wire's text limit, mid-name and unsaid.
std::string listed(const std::vector<std::string>& names, size_t budget) {
  if (names.empty()) return "none";
  std::string all;
  for (const std::string& n : names) all += (all.empty() ? "" : ", ") + n;
  if (all.size() <= budget) return all;
  const auto more = [&](size_t left) {
    return ", " + std::string(kEllipsis) + " " + std::to_string(left) + " more";
  };
  const size_t mark = more(names.size()).size();  // the longest the mark can be
  std::string out;
  size_t fit = 0;
  for (const std::string& n : names) {
    const size_t next = out.size() + (fit > 0 ? 2 : 0) + n.size();
    if (next + mark > budget) break;
    out += (fit > 0 ? ", " : "") + n;
    ++fit;
  }
  if (fit == 0) return std::string(kEllipsis) + " " + std::to_string(names.size()) + " cameras";
  return out + more(names.size() - fit);
}

// A text that may be no camera name (an operator's, a vision process's), as answers and logs
// show it: at most a name's length (cut at a character boundary, so that an answer keeps room
// for the names there are), control characters as '?' (no line of its own in the log).
std::string shown(const std::string& text) {
  size_t end = text.size();
  if (end > protocol::kMaxCameraNameBytes) {
    end = protocol::kMaxCameraNameBytes;
    while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  }
  std::string out = text.substr(0, end);
  for (char& ch : out) {
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7F) ch = '?';
  }
  return end < text.size() ? out + std::string(kEllipsis) : out;
}

std::string told(size_t processes) {
  return std::to_string(processes) + (processes == 1 ? " vision process" : " vision processes") +
         " told";
}

// The reply, cut where the list of names is, never at the end.
std::string reply(const std::string& head, const std::vector<std::string>& names,
                  const std::string& tail) {
  const size_t fixed = head.size() + tail.size();
  const size_t budget = fixed < protocol::kMaxTextBytes ? protocol::kMaxTextBytes - fixed : 0;
  return head + listed(names, budget) + tail;
}

// Every camera known now: the server's own, then the vision processes', each name once.
std::vector<std::string> camera_names(const VisionLink* local,
                                      const std::vector<net::VisionCamera>& remote) {
  std::vector<std::string> names;
  std::set<std::string> seen;
  const auto add = [&](const std::string& n) {
    if (seen.insert(n).second) names.push_back(n);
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
  if (c.text.empty() && known.empty()) {
    r.message = "no cameras to relearn";
    return r;
  }
  bool found = local && local->relearn_background(c.text);
  // Once per session: a session that runs several cameras of one name, or is told of every
  // camera (empty text: each camera it runs), needs the command once.
  std::set<uint32_t> sessions;
  for (const net::VisionCamera& v : remote) {
    if (!c.text.empty() && v.camera != c.text) continue;
    if (sessions.insert(v.session).second) server->send_to_vision(v.session, c);
    found = true;
  }
  r.ok = found;
  if (c.text.empty()) {
    r.message =
        reply("relearning background of every camera (", known, "; " + told(sessions.size()) + ")");
  } else if (found) {
    r.message = "relearning background of camera " + c.text + " (" + told(sessions.size()) + ")";
  } else {
    r.message = reply("no camera named " + shown(c.text) + " (known: ", known, ")");
  }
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

std::optional<std::string> remote_camera_warning(uint32_t session, const std::string& camera,
                                                 const VisionLink* local,
                                                 const std::vector<net::VisionCamera>& remote) {
  if (!protocol::is_camera_name(camera)) {
    return "vision session " + std::to_string(session) + " names a camera \"" + shown(camera) +
           "\", which is no camera name (" + std::string(protocol::kCameraNameRule) +
           "): relearn-background cannot reach it; give it a --camera-name";
  }
  std::vector<std::string> holders;
  if (local) {
    for (const VisionLink::CameraStatus& cam : local->cameras()) {
      if (cam.name == camera) holders.emplace_back("this server's camera");
    }
  }
  std::set<uint32_t> others;
  for (const net::VisionCamera& v : remote) {
    if (v.camera == camera && v.session != session && others.insert(v.session).second)
      holders.push_back("vision session " + std::to_string(v.session));
  }
  if (holders.empty()) return std::nullopt;
  std::string list;
  for (const std::string& h : holders) list += (list.empty() ? "" : ", ") + h;
  return "vision session " + std::to_string(session) + " names its camera " + camera +
         ", as does " + list + ": relearn-background " + camera + " reaches them all";
}

void take_commands(net::Server& server, VisionLink* local, RemoteTracks* remote, double now_s,
                   std::vector<net::Command>& out) {
  for (net::Command& c : server.take_commands()) {
    if (const auto* tracks = std::get_if<net::TracksReceived>(&c)) {
      // Taken within a tick of its arrival: now is its arrival time to a tick.
      if (remote &&
          remote->receive(tracks->session, tracks->tracks, tracks->received_unix_us, now_s)) {
        if (auto warning = remote_camera_warning(tracks->session, tracks->tracks.camera, local,
                                                 server.vision_cameras()))
          spdlog::warn("{}", *warning);
      }
      continue;
    }
    if (const auto* op = std::get_if<net::OperatorRequest>(&c)) {
      if (auto result = camera_command(*op, local, &server))
        server.send_operator_result(op->session, *result);
    }
    out.push_back(std::move(c));
  }
}

}  // namespace throng::app
