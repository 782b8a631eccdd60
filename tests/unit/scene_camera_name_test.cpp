// Camera names: what is one, the scene's default, and the name throng-vision makes from its
// URI when it is given none (stable, URL-safe, without the URI's credentials).

#include <gtest/gtest.h>

#include <string>

#include "throng/scene/camera_name.hpp"

namespace throng::scene {
namespace {

TEST(CameraName, IsUrlSafeAndAtMost64) {
  for (const char* good : {"floor", "camera-0", "Entrance.North_2", "a", "0", "-", "._-"}) {
    EXPECT_TRUE(is_camera_name(good)) << good;
  }
  EXPECT_TRUE(is_camera_name(std::string(64, 'x')));
  EXPECT_FALSE(is_camera_name(std::string(65, 'x')));
  for (const char* bad : {"", "north gate", "a/b", "a:b", "a?b", "caf\xc3\xa9", "a%20b", "a\nb"}) {
    EXPECT_FALSE(is_camera_name(bad)) << bad;
  }
}

TEST(CameraName, DefaultIsThePlaceInTheList) {
  EXPECT_EQ(default_camera_name(0), "camera-0");
  EXPECT_EQ(default_camera_name(12), "camera-12");
}

TEST(CameraName, FromUriIsReadableAndSafe) {
  EXPECT_EQ(camera_name_from_uri("v4l2:/dev/video0"), "v4l2-dev-video0");
  EXPECT_EQ(camera_name_from_uri("synthetic:people=4,seed=3"), "synthetic-people-4-seed-3");
  EXPECT_EQ(camera_name_from_uri("synthetic:"), "synthetic");
  EXPECT_EQ(camera_name_from_uri("images:/data/f_%04d.jpg?fps=7"), "images-data-f_-04d.jpg");
  // Credentials never end up in a name that is logged and shown to operators.
  EXPECT_EQ(camera_name_from_uri("rtsp://admin:s3cret@10.0.0.5:554/stream1"),
            "rtsp-10.0.0.5-554-stream1");
  EXPECT_EQ(camera_name_from_uri("rtsp://10.0.0.5/a@b"), "rtsp-10.0.0.5-a-b");  // '@' in the path
  EXPECT_EQ(camera_name_from_uri(""), "camera-0");
  EXPECT_EQ(camera_name_from_uri("::/?x"), "camera-0");
  for (const char* uri : {"v4l2:/dev/video0", "file:clip one.mp4", "rtsp://u:p@h/s", "--a--"}) {
    EXPECT_TRUE(is_camera_name(camera_name_from_uri(uri))) << uri;
  }
}

// The hash of a long URI is pinned: a vision host keeps its camera's name across hosts,
// compilers and versions, or operators' scripts stop finding it. It is made from the URI
// without its credentials and query, so a new password or token neither renames the camera
// nor leaves a trace of the old one in the name.
TEST(CameraName, LongUriNamesAreStableAndLeaveSecretsOut) {
  const std::string uri =
      "rtsp://admin:s3cret@cameras.venue.example:554/streams/main-hall/north-balcony/"
      "high-quality?token=1";
  const std::string expected = "rtsp-cameras.venue.example-554-streams-main-hall-north-9eeb1f5f";
  EXPECT_EQ(camera_name_from_uri(uri), expected);
  EXPECT_EQ(
      camera_name_from_uri("rtsp://operator:an0ther@cameras.venue.example:554/streams/main-hall/"
                           "north-balcony/high-quality?token=2"),
      expected);
  EXPECT_EQ(camera_name_from_uri(
                "rtsp://cameras.venue.example:554/streams/main-hall/north-balcony/high-quality"),
            expected);
}

TEST(CameraName, LongUrisStayApartWithinTheLimit) {
  const std::string base = "file:/srv/recordings/" + std::string(80, 'x');
  const std::string a = camera_name_from_uri(base + "/one.mp4");
  const std::string b = camera_name_from_uri(base + "/two.mp4");
  EXPECT_TRUE(is_camera_name(a)) << a;
  EXPECT_TRUE(is_camera_name(b)) << b;
  EXPECT_EQ(a.size(), kMaxCameraNameBytes);
  EXPECT_EQ(a, "file-srv-recordings-" + std::string(35, 'x') + "-c102c229");
  EXPECT_EQ(b, "file-srv-recordings-" + std::string(35, 'x') + "-ab097de3");
}

}  // namespace
}  // namespace throng::scene
