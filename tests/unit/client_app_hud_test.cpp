// throng-client's HUD numbers: fps and kbit/s over one-second windows, RTT and snapshot age
// from the session, mode and scores from events, the event lines, and what the connection
// state shows (the "reconnecting…" overlay).

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "hud_counters.hpp"

namespace {

using namespace throng;
using client::ConnectionState;
using client_app::HudCounters;
using protocol::Event;
using protocol::EventKind;

Event event(EventKind kind, int32_t value = 0, uint32_t agent = 0, std::string text = {}) {
  Event e;
  e.kind = kind;
  e.value = value;
  e.agent_id = agent;
  e.text = std::move(text);
  return e;
}

TEST(ClientAppHud, FramesPerSecondOverAWindow) {
  HudCounters c;
  for (int i = 0; i <= 30; ++i) c.frame(10.0 + i / 30.0);
  EXPECT_NEAR(c.fps(), 31.0, 0.5);  // 31 frames counted when the window of 1 s closes
  for (int i = 1; i <= 60; ++i) c.frame(11.0 + i / 60.0);
  EXPECT_NEAR(c.fps(), 60.0, 0.5);
}

TEST(ClientAppHud, ReceivedKilobitsRttAndAge) {
  HudCounters c;
  client::ClientStats s;
  s.bytes = 1000;
  s.rtt_ms = 3.5;
  c.network(0.0, s, {});
  EXPECT_FLOAT_EQ(c.kbps(), 0);
  s.bytes = 1000 + 125'000;  // 1 Mbit in 2 s
  const std::vector<float> ages{10, 20};
  c.network(2.0, s, ages);
  EXPECT_NEAR(c.kbps(), 500.0, 1e-3);
  render::Hud hud;
  c.fill(hud);
  EXPECT_FLOAT_EQ(hud.rtt_ms, 3.5f);
  EXPECT_FLOAT_EQ(hud.snapshot_age_ms, 15);
  EXPECT_NEAR(hud.kbps, 500.0, 1e-3);
  // No new age samples: the last age stays. A new connection's counters start again at 0.
  s.bytes = 10;
  c.network(2.5, s, {});
  c.network(3.6, s, {});
  c.fill(hud);
  EXPECT_FLOAT_EQ(hud.snapshot_age_ms, 15);
  EXPECT_FLOAT_EQ(hud.kbps, 0);
}

TEST(ClientAppHud, ModeScoresAndLinesFromEvents) {
  HudCounters c;
  const std::vector<protocol::TeamInfo> teams{{1, "red", 0xff0000}, {2, "blue", 0xff}};
  c.set_teams(teams);
  c.event(event(EventKind::ModeChange, 1, 0, "herding"));
  c.event(event(EventKind::RoundStarted, 2));
  c.event(event(EventKind::Score, 4, 2, "blue"));
  c.event(event(EventKind::Score, 1, 5, ""));         // a team the scene did not list
  c.event(event(EventKind::Score, 9, 0, "no team"));  // 0 is not a team: ignored
  c.event(event(EventKind::TrackAppeared, 0, 17));    // counted by the world, not listed
  c.event(event(EventKind::RoundEnded, 2, 0, "blue wins"));
  render::Hud hud;
  c.fill(hud);
  EXPECT_EQ(hud.mode, "herding");
  // Only teams that scored (red never did), named from the scene when the event has no name.
  ASSERT_EQ(hud.scores.size(), 2u);
  EXPECT_EQ(hud.scores[0].id, 2);
  EXPECT_EQ(hud.scores[0].name, "blue");
  EXPECT_EQ(hud.scores[0].score, 4);
  EXPECT_EQ(hud.scores[1].id, 5);
  EXPECT_EQ(hud.scores[1].name, "team 5");
  c.event(event(EventKind::Score, 2, 1, ""));
  EXPECT_EQ(c.scores().back().name, "red");
  EXPECT_EQ(hud.lines, (std::vector<std::string>{"mode: herding", "round 2 started",
                                                 "round ended: blue wins"}));
  for (int i = 0; i < 10; ++i) {
    std::string text = std::to_string(i);  // (not "n" + ...: GCC 12's -Wrestrict misfires)
    c.event(event(EventKind::Notice, 0, 0, text));
  }
  c.fill(hud);
  ASSERT_EQ(hud.lines.size(), HudCounters::kMaxLines);
  EXPECT_EQ(hud.lines.back(), "9");
  c.event(event(EventKind::ModeChange, 2, 0, ""));
  EXPECT_EQ(c.mode(), "mode 2");
}

// Scores count per round, and a new mode starts with none (SPEC.md §3.5).
TEST(ClientAppHud, ScoresStartAgainWithARoundOrAMode) {
  HudCounters c;
  c.event(event(EventKind::Score, 4, 2, "blue"));
  ASSERT_EQ(c.scores().size(), 1u);
  c.event(event(EventKind::RoundStarted, 2));
  EXPECT_TRUE(c.scores().empty());
  c.event(event(EventKind::Score, 1, 3, "green"));
  ASSERT_EQ(c.scores().size(), 1u);
  EXPECT_EQ(c.scores()[0].id, 3);
  c.event(event(EventKind::ModeChange, 2, 0, "evacuation"));
  EXPECT_TRUE(c.scores().empty());
  EXPECT_EQ(c.mode(), "evacuation");
}

TEST(ClientAppHud, EventInboxIsBoundedAndThreadSafe) {
  client_app::EventInbox inbox;
  std::thread producer([&] {
    for (int i = 0; i < 3000; ++i) inbox.push(event(EventKind::Notice, i));
  });
  size_t taken = 0;
  int last = -1;
  while (last < 2999) {
    for (const auto& e : inbox.take()) {
      EXPECT_GT(e.value, last);  // in order, the oldest dropped first
      last = e.value;
      ++taken;
    }
  }
  producer.join();
  EXPECT_LE(taken, 3000u);
  for (int i = 0; i < 2000; ++i) inbox.push(event(EventKind::Notice, i));
  const auto kept = inbox.take();
  ASSERT_EQ(kept.size(), client_app::EventInbox::kMaxQueued);
  EXPECT_EQ(kept.back().value, 1999);
}

TEST(ClientAppHud, ConnectionTextShowsReconnecting) {
  auto t = client_app::connection_text(ConnectionState::Streaming, true, "h:1", "");
  EXPECT_EQ(t.status, "streaming h:1");
  EXPECT_TRUE(t.overlay.empty());
  t = client_app::connection_text(ConnectionState::Connecting, false, "h:1", "");
  EXPECT_EQ(t.overlay, "connecting\u2026");
  for (auto s :
       {ConnectionState::Connecting, ConnectionState::Handshaking, ConnectionState::Backoff}) {
    t = client_app::connection_text(s, true, "h:1", "connection lost");
    EXPECT_EQ(t.overlay, "reconnecting\u2026") << static_cast<int>(s);
  }
  EXPECT_NE(t.status.find("connection lost"), std::string::npos);
  t = client_app::connection_text(ConnectionState::Rejected, false, "h:1", "bad credentials");
  EXPECT_EQ(t.overlay, "refused: bad credentials");
}

}  // namespace
