#pragma once
// What one frame shows, as plain data: the floor plan (fixed per scene), the agents (one
// instance each, uploaded to the GPU as they are), where the camera looks and the HUD. The
// render client fills a Frame from the network (client/app), tests and the benchmark fill one
// by hand, and `--snapshot FILE` fills one from a saved file (snapshot_file.hpp). The renderer
// draws a Frame and keeps nothing of it but trail history.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace throng::render {

// Render errors (no GL 3.3 context, a shader that does not compile, a framebuffer the driver
// refuses, an unreadable snapshot file) are exceptions of this type: they happen at start-up,
// and throng-client catches them at its edge and exits with the message.
class RenderError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// The scene as the server describes it (protocol SceneInfo), in metres.
struct FloorPlan {
  struct Wall {
    float ax = 0, ay = 0, bx = 0, by = 0;
  };
  struct Zone {
    std::string name;  // "capture: NAME" marks a herding pen; goals and exits otherwise
    float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  };
  struct Team {
    uint8_t id = 0;  // 1..255
    std::string name;
    uint32_t color_rgb = 0;  // 0xRRGGBB
  };
  std::string name;
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  std::vector<Wall> walls;
  std::vector<Zone> zones;
  std::vector<Team> teams;
};

// Values of AgentInstance::kind: the same numbers as protocol::WireKind.
enum class AgentKind : uint8_t { Virtual = 0, Tracked = 1, Remote = 2 };
// Bits of AgentInstance::flags: the same bits as the protocol's agent flags.
inline constexpr uint8_t kAgentLeader = 1u << 0;
inline constexpr uint8_t kAgentPlayer = 1u << 1;
inline constexpr uint8_t kAgentHeadingFree = 1u << 2;
inline constexpr uint8_t kAgentGhost = 1u << 3;
// Bits of AgentInstance::mark: this client's view of the agent.
inline constexpr uint8_t kMarkOwnLeader = 1u << 0;  // the player's own leader
inline constexpr uint8_t kMarkFollowed = 1u << 1;   // the camera follows it

// One agent as drawn. 20 bytes, the layout of the instance buffer.
struct AgentInstance {
  uint32_t id = 0;     // wire id (trails are kept by id)
  float x = 0, y = 0;  // m
  float heading = 0;   // rad, 0 along +x, counter-clockwise
  uint8_t kind = 0;    // AgentKind
  uint8_t team = 0;    // 0: none, else FloorPlan::Team::id
  uint8_t flags = 0;   // kAgent*
  uint8_t mark = 0;    // kMark*
};
static_assert(sizeof(AgentInstance) == 20);

// Where the camera looks: the world point at the framebuffer's centre and the scale. The scale
// is the same along both axes, so the world is never stretched (camera.hpp fits, pans, zooms).
struct View2D {
  float center_x = 0, center_y = 0;  // m
  float px_per_m = 10;               // framebuffer pixels per metre
  int width = 1280, height = 720;    // framebuffer pixels
};

struct HudTeam {
  uint8_t id = 0;
  std::string name;
  int32_t score = 0;
};

// The heads-up display: numbers the client measured and the server's counts.
struct Hud {
  bool visible = true;
  float fps = 0;
  float rtt_ms = 0;
  float snapshot_age_ms = 0;
  float kbps = 0;  // received, kbit/s
  uint32_t virtual_agents = 0, tracked_agents = 0, ghosts = 0, remote_agents = 0;
  uint32_t people = 0;  // tracked people (tracked + ghosts)
  std::string mode;     // game mode, "" when unknown
  std::vector<HudTeam> scores;
  std::string status;              // connection state, one line ("streaming 127.0.0.1:7777")
  std::string overlay;             // large centred text ("reconnecting…"); empty: none
  std::vector<std::string> lines;  // recent events, newest last
};

struct Frame {
  const FloorPlan* plan = nullptr;  // null: no floor drawn
  std::span<const AgentInstance> agents;
  View2D view;
  Hud hud;
  bool trails = false;  // short trails behind tracked people and remote players
  double time_s = 0;    // render time (s, any origin; increasing): trail ageing
};

}  // namespace throng::render
