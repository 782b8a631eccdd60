// throng-calibrate as a user runs it: fit and write a camera file, check it, and the exit codes
// for bad input (2) and degenerate points (3).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "throng/vision/calibration.hpp"

#ifndef THRONG_CALIBRATE_EXE
#error "THRONG_CALIBRATE_EXE must name the throng-calibrate executable"
#endif

namespace {

struct ToolRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

// Runs the tool with no display, so that --window must refuse.
ToolRun run(const std::string& args) {
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY '" +
                          std::string(THRONG_CALIBRATE_EXE) + "' " + args + " 2>&1";
  ToolRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class VisionCalibrateCli : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("throng_calibrate_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

// 100 px per metre, origin at pixel (30, 20).
const char* kImage = "\"30,20;600,20;30,450;600,450;320,240\"";
const char* kFloor = "\"0,0;5.7,0;0,4.3;5.7,4.3;2.9,2.2\"";

}  // namespace

TEST_F(VisionCalibrateCli, FitsWritesAndChecks) {
  const auto cam = dir_ / "cam.json";
  ToolRun r = run(std::string("--size 640x480 --image-points ") + kImage + " --floor-points " +
                  kFloor + " --camera-height 6 --nadir 2.9,2.2 --out '" + cam.string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("RMS error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote"), std::string::npos) << r.output;
  auto calib = throng::vision::Calibration::load(cam);
  ASSERT_TRUE(calib) << calib.error().message;
  EXPECT_EQ(calib->image_size(), cv::Size(640, 480));
  EXPECT_EQ(calib->geometry().height_m, 6.0);
  const cv::Point2f f = calib->image_to_floor({130, 120});
  EXPECT_NEAR(f.x, 1.0, 1e-4);
  EXPECT_NEAR(f.y, 1.0, 1e-4);

  // --check with points, as JSON: a good fit.
  r = run("--check '" + cam.string() + "' --image-points \"130,120;330,20\" --floor-points " +
          "\"1,1;3,0.05\" --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["points"], 2);
  EXPECT_NEAR(j["residuals_m"][0].get<double>(), 0.0, 1e-4);
  EXPECT_NEAR(j["residuals_m"][1].get<double>(), 0.05, 1e-4);
  EXPECT_NEAR(j["pixels_per_metre_at_centre"].get<double>(), 100.0, 0.1);

  // With a fisheye lens: still fits (the points are then taken as distorted pixels).
  r = run(std::string("--size 640x480 --image-points ") + kImage + " --floor-points " + kFloor +
          " --fisheye-k 300,300,320,240 --fisheye-d 0,0,0,0 --json");
  ASSERT_EQ(r.code, 0) << r.output;
}

TEST_F(VisionCalibrateCli, BadInputExitsTwo) {
  struct Case {
    std::string args;
    const char* says;
  };
  const std::string cam = (dir_ / "x.json").string();
  const Case cases[] = {
      {std::string("--size 640x480 --image-points \"30,20;600,abc\" --floor-points ") + kFloor,
       "not a finite number"},
      {std::string("--size 640x480 --image-points \"30,20;600,20;30,450\" --floor-points ") +
           kFloor,
       "3 image points but 5 floor points"},
      {std::string("--size 640by480 --image-points ") + kImage + " --floor-points " + kFloor,
       "--size"},
      {std::string("--image-points ") + kImage + " --floor-points " + kFloor, "--size"},
      {"--size 640x480 --image-points \"1,2;3,4;5,7\" --floor-points \"1,2;3,4;5,7\"",
       "at least 4"},
      {"--check '" + cam + "'", "no such file"},
      {std::string("--size 640x480 --image-points ") + kImage + " --floor-points " + kFloor +
           " --fisheye-k 300,300,320",
       "--fisheye-k"},
      {std::string("--size 640x480 --image-points ") + kImage + " --floor-points " + kFloor +
           " --camera-height -1",
       "--camera-height"},
      {"--size 640x480 --image '" + (dir_ / "none.png").string() + "' --window --floor-points " +
           kFloor,
       "--image"},
      {"--no-such-option", "--no-such-option"},
  };
  for (const Case& c : cases) {
    const ToolRun r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(cam));
}

TEST_F(VisionCalibrateCli, WindowWithoutDisplayIsRefused) {
  // A small image to click on; no display in the test's environment.
  const auto img = dir_ / "frame.ppm";
  {
    std::ofstream out(img, std::ios::binary);
    out << "P6\n8 6\n255\n" << std::string(8 * 6 * 3, '\x40');
  }
  const ToolRun r = run("--image '" + img.string() + "' --window --floor-points " + kFloor);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("display"), std::string::npos) << r.output;
}

TEST_F(VisionCalibrateCli, DegeneratePointsExitThree) {
  ToolRun r =
      run("--size 640x480 --image-points \"0,0;100,100;200,200;300,300\" --floor-points "
          "\"0,0;1,1;2,2;3,3\"");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("degenerate"), std::string::npos) << r.output;
  // Three collinear of four.
  r =
      run("--size 640x480 --image-points \"0,0;100,0;200,0;50,300\" --floor-points "
          "\"0,0;1,0;2,0;0.5,3\"");
  EXPECT_EQ(r.code, 3) << r.output;
}

// From footage alone: a tilted synthetic camera is recovered from its walkers (the full figures
// at tilts 0, 30 and 50 are in docs/vision.md; this holds a looser floor on a shorter clip).
TEST_F(VisionCalibrateCli, FromVideoRecoversTheCamera) {
  const auto out = dir_ / "from_video.json";
  const ToolRun r =
      run("--from-video 'synthetic:people=15,seed=11,frames=300,tilt=30,camera_height=6,fov=70' "
          "--person-height 1.72 --json --out '" +
          out.string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_NEAR(j["tilt_deg"].get<double>(), 30, 4) << r.output;
  EXPECT_NEAR(j["truth"]["height_ratio"].get<double>(), 1, 0.15) << r.output;
  EXPECT_LT(j["truth"]["nadir_error_fraction"].get<double>(), 0.03) << r.output;
  EXPECT_GT(j["observations"].get<int>(), 100);
  auto calib = throng::vision::Calibration::load(out);
  ASSERT_TRUE(calib) << calib.error().message;
  EXPECT_NEAR(calib->geometry().height_m, j["camera_height_m"].get<double>(), 1e-6);
  EXPECT_EQ(calib->image_size(), cv::Size(640, 480));
}

TEST_F(VisionCalibrateCli, FromVideoRefusesFootageWithoutWalkers) {
  const ToolRun r = run("--from-video 'synthetic:people=0,frames=40' --out '" +
                        (dir_ / "none.json").string() + "'");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("cannot calibrate"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("isolated people"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "none.json"));
  const ToolRun mixed = run("--from-video 'synthetic:people=2' --image-points \"1,2\"");
  EXPECT_EQ(mixed.code, 2) << mixed.output;
  const ToolRun height = run("--from-video 'synthetic:people=2' --person-height 3");
  EXPECT_EQ(height.code, 2) << height.output;
  EXPECT_NE(height.output.find("person_height_m"), std::string::npos) << height.output;
}
