#pragma once
// Operators' commands that are the cameras' rather than the world's (RelearnBackground): the
// server's own cameras (VisionLink) and the vision processes' (net::Server::vision_cameras(),
// the names their TrackSets gave), found by name and told at once, on the simulation thread.
// The director sees these commands only so that they are recorded with the others.

#include <optional>

#include "throng/net/server.hpp"
#include "throng/protocol/control.hpp"
#include "vision_runtime.hpp"

namespace throng::app {

// For a cameras' command, its answer (done: the cameras named were told; refused: no such
// camera, and the names there are), logged as the director logs its own; nullopt for any
// other command. `local` and `server` may be null (no camera of its own, no network).
std::optional<protocol::OperatorResult> camera_command(const net::OperatorRequest& request,
                                                       VisionLink* local, net::Server* server);

}  // namespace throng::app
