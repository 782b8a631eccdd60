// throng-server's remote cameras (server/app/vision_runtime.hpp): one fusion camera per
// (session, camera), ages from the server's own clock, and a vision host's clock offset that
// does not make live data look late.

#include <gtest/gtest.h>

#include "vision_runtime.hpp"

namespace throng::test {
namespace {

protocol::TrackSet set_of(std::string camera, uint32_t sequence, uint64_t capture_unix_us) {
  protocol::TrackSet s;
  s.camera = std::move(camera);
  s.sequence = sequence;
  s.capture_unix_us = capture_unix_us;
  s.tracks.push_back({7, protocol::TrackState::Confirmed, 3.0f, 4.0f, 1.0f, 0.0f});
  return s;
}

fusion::TickTracks collect(app::RemoteTracks& r, double now_s) {
  fusion::TickTracks out;
  r.collect(out, now_s);
  return out;
}

TEST(RemoteTracks, SameCameraNameFromTwoHostsIsTwoCameras) {
  app::RemoteTracks r;
  r.receive(1, set_of("v4l2:/dev/video0", 1, 1'000'000), 1'010'000, 10.0);
  r.receive(2, set_of("v4l2:/dev/video0", 1, 1'000'000), 1'010'000, 10.0);
  const auto out = collect(r, 10.0);
  ASSERT_EQ(out.cameras.size(), 2u);
  EXPECT_NE(out.cameras[0].camera, out.cameras[1].camera);
  EXPECT_EQ(out.cameras[0].tracks.size(), 1u);
  EXPECT_FLOAT_EQ(out.cameras[0].tracks[0].x, 3.0f);
  EXPECT_EQ(out.cameras[0].tracks[0].state, fusion::TrackState::Confirmed);
}

TEST(RemoteTracks, AgeGrowsWithTheServersClockUntilANewSetArrives) {
  app::RemoteTracks r;
  r.receive(1, set_of("cam", 1, 5'000'000), 5'020'000, 100.0);
  EXPECT_NEAR(collect(r, 100.0).cameras.at(0).age_s, 0.0, 1e-9);
  EXPECT_NEAR(collect(r, 100.4).cameras.at(0).age_s, 0.4, 1e-9);
  r.receive(1, set_of("cam", 2, 5'433'000), 5'453'000, 100.433);
  const auto out = collect(r, 100.45);
  EXPECT_EQ(out.cameras.at(0).sequence, 2u);
  EXPECT_NEAR(out.cameras.at(0).age_s, 0.017, 1e-6);
}

// A vision host with no clock sync: its captures look 10 min old or 10 min in the future.
// Only the excess over its usual lag counts, so its live sets are not late.
TEST(RemoteTracks, ClockOffsetOfTheVisionHostDoesNotAgeLiveSets) {
  for (const double offset_s : {600.0, -600.0, 0.7}) {
    app::RemoteTracks r;
    uint64_t capture = 2'000'000'000;
    double now = 50.0;
    const auto received = [&](double lag_s) {
      return static_cast<uint64_t>(static_cast<double>(capture) + (offset_s + lag_s) * 1e6);
    };
    for (uint32_t k = 1; k <= 30; ++k) {  // a steady 20 ms network delay
      r.receive(1, set_of("cam", k, capture), received(0.020), now);
      capture += 33'000;
      now += 0.033;
    }
    EXPECT_LT(collect(r, now - 0.033).cameras.at(0).age_s, 0.01) << offset_s;
    // One set held up 150 ms more than usual looks 150 ms old on arrival.
    r.receive(1, set_of("cam", 31, capture), received(0.170), now);
    EXPECT_NEAR(collect(r, now).cameras.at(0).age_s, 0.15, 0.005) << offset_s;
    // And a set that arrives absurdly late is clamped, not believed to be live.
    r.receive(1, set_of("cam", 32, capture), received(30.0), now);
    EXPECT_NEAR(collect(r, now).cameras.at(0).age_s, app::RemoteTracks::kMaxRemoteDelayS, 1e-9);
  }
}

TEST(RemoteTracks, CamerasAreForgottenLongAfterTheyStopAndTheirNumberIsCapped) {
  app::RemoteTracks r;
  r.receive(1, set_of("cam", 1, 0), 0, 0.0);
  EXPECT_EQ(collect(r, app::RemoteTracks::kForgetAfterS - 1).cameras.size(), 1u);
  EXPECT_EQ(collect(r, app::RemoteTracks::kForgetAfterS + 1).cameras.size(), 0u);
  for (uint32_t s = 0; s < app::RemoteTracks::kMaxRemoteCameras + 5; ++s) {
    r.receive(s, set_of("cam", 1, 0), 0, 100.0);
  }
  EXPECT_EQ(r.camera_count(), app::RemoteTracks::kMaxRemoteCameras);
  EXPECT_EQ(r.refused(), 5u);
}

}  // namespace
}  // namespace throng::test
