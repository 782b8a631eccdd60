// Options of the synthetic camera: defaults, good values, and clear errors for bad ones.

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "throng/vision/synthetic.hpp"

namespace tv = throng::vision;

namespace {

std::string error_of(std::string_view opts) {
  auto r = tv::parse_synthetic_options(opts);
  EXPECT_FALSE(r.has_value()) << opts;
  if (r.has_value()) return {};
  EXPECT_EQ(r.error().code, tv::ErrorCode::BadInput) << r.error().message;
  return r.error().message;
}

}  // namespace

TEST(SynthOptions, EmptyGivesDefaults) {
  auto r = tv::parse_synthetic_options("");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->people, 12);
  EXPECT_EQ(r->seed, 1u);
  EXPECT_EQ(r->width, 640);
  EXPECT_EQ(r->height, 480);
  EXPECT_DOUBLE_EQ(r->fps, 30);
  EXPECT_LT(r->frames, 0);
  EXPECT_FALSE(r->realtime);
  EXPECT_TRUE(r->lights.empty());
  EXPECT_TRUE(tv::validate_synthetic_config(*r).has_value());
}

TEST(SynthOptions, GoodValues) {
  auto r = tv::parse_synthetic_options(
      "people=15,seed=42,width=320,height=240,fps=25,frames=100,realtime=1,camera_height=6,"
      "fov=70,cx=1.5,cy=-2,noise=0,groups=0.5,standstill=1,stop_min=1,stop_max=2,empty=3,"
      "lights=off@5+on@8.5,off_gain=0.3,off_gradient=0,drift=0.1,drift_period=20,shadow=0,"
      "light_azimuth=-90,light_elevation=90,speed=1");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->people, 15);
  EXPECT_EQ(r->seed, 42u);
  EXPECT_EQ(r->width, 320);
  EXPECT_EQ(r->height, 240);
  EXPECT_DOUBLE_EQ(r->fps, 25);
  EXPECT_EQ(r->frames, 100);
  EXPECT_TRUE(r->realtime);
  EXPECT_DOUBLE_EQ(r->camera_height_m, 6);
  EXPECT_DOUBLE_EQ(r->fov_deg, 70);
  EXPECT_DOUBLE_EQ(r->cx, 1.5);
  EXPECT_DOUBLE_EQ(r->cy, -2);
  EXPECT_DOUBLE_EQ(r->noise, 0);
  EXPECT_DOUBLE_EQ(r->groups, 0.5);
  EXPECT_DOUBLE_EQ(r->standstill, 1);
  EXPECT_DOUBLE_EQ(r->stop_min_s, 1);
  EXPECT_DOUBLE_EQ(r->stop_max_s, 2);
  EXPECT_DOUBLE_EQ(r->empty_s, 3);
  ASSERT_EQ(r->lights.size(), 2u);
  EXPECT_FALSE(r->lights[0].on);
  EXPECT_DOUBLE_EQ(r->lights[0].time_s, 5);
  EXPECT_TRUE(r->lights[1].on);
  EXPECT_DOUBLE_EQ(r->lights[1].time_s, 8.5);
  EXPECT_DOUBLE_EQ(r->off_gain, 0.3);
  EXPECT_DOUBLE_EQ(r->drift, 0.1);
  EXPECT_DOUBLE_EQ(r->drift_period_s, 20);
  EXPECT_DOUBLE_EQ(r->shadow, 0);
  EXPECT_DOUBLE_EQ(r->light_azimuth_deg, -90);
  EXPECT_DOUBLE_EQ(r->light_elevation_deg, 90);
  EXPECT_DOUBLE_EQ(r->speed, 1);
}

TEST(SynthOptions, FormatParsesBack) {
  auto r = tv::parse_synthetic_options("people=3,seed=7,frames=9,lights=off@1.25+on@2,drift=0.05");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const std::string text = tv::format_synthetic_options(*r);
  auto back = tv::parse_synthetic_options(text);
  ASSERT_TRUE(back.has_value()) << text << ": " << back.error().message;
  EXPECT_EQ(tv::format_synthetic_options(*back), text);
  EXPECT_EQ(back->frames, 9);
  ASSERT_EQ(back->lights.size(), 2u);
  EXPECT_DOUBLE_EQ(back->lights[0].time_s, 1.25);
  EXPECT_DOUBLE_EQ(back->drift, 0.05);
}

TEST(SynthOptions, TrailingCommaAndZeroPeople) {
  auto r = tv::parse_synthetic_options("people=0,");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->people, 0);
}

TEST(SynthOptions, UnknownKeyIsNamed) {
  const std::string m = error_of("people=3,colour=red");
  EXPECT_NE(m.find("unknown option 'colour'"), std::string::npos) << m;
  EXPECT_NE(m.find("people"), std::string::npos) << m;  // lists the known keys
}

TEST(SynthOptions, BadNumbersAreNamed) {
  for (const char* opts : {"people=abc", "people=3.5", "people=", "people=12x", "fps=fast", "fps=0",
                           "noise=1e400", "fov=nan", "seed=-1", "frames=-5"}) {
    const std::string m = error_of(opts);
    const std::string key = std::string(opts).substr(0, std::string(opts).find('='));
    EXPECT_NE(m.find("'" + key + "'"), std::string::npos) << opts << ": " << m;
  }
}

TEST(SynthOptions, NegativePeopleIsAnError) {
  const std::string m = error_of("people=-1");
  EXPECT_NE(m.find("'people'"), std::string::npos) << m;
  EXPECT_NE(m.find("-1"), std::string::npos) << m;
  EXPECT_NE(m.find("[0, 500]"), std::string::npos) << m;
}

TEST(SynthOptions, TiltSoftnessAndFloor) {
  auto r = tv::parse_synthetic_options("tilt=30,shadow_softness=0,light_elevation=10,floor=zebra");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_DOUBLE_EQ(r->tilt_deg, 30);
  EXPECT_DOUBLE_EQ(r->shadow_softness, 0);
  EXPECT_DOUBLE_EQ(r->light_elevation_deg, 10);
  EXPECT_EQ(r->floor, tv::SyntheticFloor::Zebra);
  auto back = tv::parse_synthetic_options(tv::format_synthetic_options(*r));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_DOUBLE_EQ(back->tilt_deg, 30);
  EXPECT_EQ(back->floor, tv::SyntheticFloor::Zebra);
  auto plain = tv::parse_synthetic_options("");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->floor, tv::SyntheticFloor::Random);
  EXPECT_DOUBLE_EQ(plain->tilt_deg, 0);
}

TEST(SynthOptions, OutOfRangeValues) {
  for (const char* opts :
       {"width=8", "height=100000", "camera_height=1.8", "off_gain=0", "groups=1.5", "realtime=yes",
        "shadow=-0.1", "light_elevation=5", "tilt=61", "shadow_softness=3", "floor=grass"}) {
    const std::string m = error_of(opts);
    const std::string key = std::string(opts).substr(0, std::string(opts).find('='));
    EXPECT_NE(m.find("'" + key + "'"), std::string::npos) << opts << ": " << m;
  }
  const std::string m = error_of("stop_min=5,stop_max=2");
  EXPECT_NE(m.find("stop_max"), std::string::npos) << m;
}

TEST(SynthOptions, MissingValueAndBadLights) {
  EXPECT_NE(error_of("people").find("'people'"), std::string::npos);
  for (const char* opts :
       {"lights=off", "lights=dim@3", "lights=off@x", "lights=off@5+on@2", "lights=off@-1"}) {
    const std::string m = error_of(opts);
    EXPECT_NE(m.find("'lights'"), std::string::npos) << opts << ": " << m;
  }
}

TEST(SynthOptions, ValidateCatchesCodeBuiltConfigs) {
  tv::SyntheticConfig c;
  c.people = -2;
  EXPECT_FALSE(tv::validate_synthetic_config(c).has_value());
  c = {};
  c.fps = 0;
  EXPECT_FALSE(tv::validate_synthetic_config(c).has_value());
}

TEST(SynthOptions, MotLine) {
  tv::GroundTruthPerson p;
  p.id = 7;
  p.box = cv::Rect2f(10.5f, 20.25f, 30, 40);
  p.floor = cv::Point2f(1.5f, -2.25f);
  p.visible = true;
  std::ostringstream s;
  tv::write_mot_line(s, 0, p);
  EXPECT_EQ(s.str(), "1,7,10.50,20.25,30.00,40.00,1,1.5000,-2.2500,0\n");
  p.visible = false;
  std::ostringstream s2;
  tv::write_mot_line(s2, 41, p);
  EXPECT_EQ(s2.str().substr(0, 5), "42,7,");
  EXPECT_NE(s2.str().find(",0,1.5000,"), std::string::npos) << s2.str();
}
