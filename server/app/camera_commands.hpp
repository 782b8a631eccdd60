#pragma once
// What the server's loop does with the network's commands before each tick, where the cameras
// are (the director owns none): remote track sets go to RemoteTracks, and the cameras' operator
// command (RelearnBackground) is answered here, for the server's own cameras (VisionLink) and
// the vision processes' (net::Server::vision_cameras(), the names their TrackSets gave), found
// by name and told at once. The director still gets that command, so that it is recorded with
// the others.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "throng/net/server.hpp"
#include "throng/protocol/control.hpp"
#include "vision_runtime.hpp"

namespace throng::app {

// For a cameras' command, its answer (done: the cameras named were told, and how many vision
// processes; refused: no such camera, and the names there are), logged as the director logs
// its own; nullopt for any other command. `local` and `server` may be null (no camera of its
// own, no network).
std::optional<protocol::OperatorResult> camera_command(const net::OperatorRequest& request,
                                                       VisionLink* local, net::Server* server);

// For a vision session's camera that fusion has just taken on, what an operator should know:
// a name that breaks the rule (no relearn-background reaches it), or one that the server's own
// cameras or other vision sessions hold too (one relearn-background reaches them all).
// `remote` is net::Server::vision_cameras(). nullopt when the name is the camera's own.
std::optional<std::string> remote_camera_warning(uint32_t session, const std::string& camera,
                                                 const VisionLink* local,
                                                 const std::vector<net::VisionCamera>& remote);

// One tick's commands from the network: track sets to `remote` (nothing of them to `out`),
// cameras' commands answered, and every command but the track sets appended to `out` for the
// director. `local` and `remote` may be null.
void take_commands(net::Server& server, VisionLink* local, RemoteTracks* remote, double now_s,
                   std::vector<net::Command>& out);

}  // namespace throng::app
