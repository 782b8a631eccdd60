#pragma once
// What the game rules tell the world outside: visitors in, events out.

#include <cstdint>
#include <string>

#include "throng/sim/world.hpp"

namespace throng::game {

// A tracked person as the rules see them (fusion's output for this tick). Ghosts are people
// the cameras lost for now: the crowd still reacts to them, and their (virtual) agents are
// never picked as free agents.
struct Visitor {
  sim::AgentId agent;
  sim::Vec2 position;
  sim::Vec2 velocity;
  bool ghost = false;
};

// An event for clients (the lead maps it onto protocol::Event).
struct GameEvent {
  enum class Kind : uint8_t { Score, RoundStarted, RoundEnded, ModeChanged, ExitFlow, Notice };
  Kind kind = Kind::Notice;
  uint8_t team = 0;   // Score: the team; RoundEnded: the winner (0: a draw)
  int32_t value = 0;  // Score: the team's new score; RoundStarted/RoundEnded: the round
                      // number; ModeChanged: the sim::GameMode; ExitFlow: agents through the
                      // exit since the evacuation began
  std::string text;   // RoundEnded: who won; ModeChanged: the mode's name; ExitFlow: the
                      // exit's goal name; Notice: the message
  float rate = 0.0f;  // ExitFlow: agents/s through the exit over the last report interval
  friend bool operator==(const GameEvent&, const GameEvent&) = default;
};

[[nodiscard]] const char* event_kind_name(GameEvent::Kind kind);

}  // namespace throng::game
