// Hand-labelled head points: the label file's checks and the scoring rules of head_points.hpp.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "throng/vision/head_points.hpp"

namespace tv = throng::vision;

namespace {

std::filesystem::path write_labels(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("throng_points_" + name + ".csv");
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& text) {
  const auto path = write_labels("bad", text);
  auto read = tv::read_head_labels(path);
  std::filesystem::remove(path);
  return read ? std::string() : read.error().message;
}

tv::HeadLabel label(float x, float y, bool certain = true) {
  return tv::HeadLabel{{x, y}, certain, 0};
}

}  // namespace

TEST(VisionPoints, ReadsLabelsByFrame) {
  const auto path = write_labels("good", "frame,x,y,certain\n0,10,20,1\n0,30.5,40,0\n\n7,1,2,1\n");
  auto read = tv::read_head_labels(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_EQ(read->size(), 2u);
  ASSERT_EQ(read->at(0).size(), 2u);
  EXPECT_FLOAT_EQ(read->at(0)[1].point.x, 30.5f);
  EXPECT_FALSE(read->at(0)[1].certain);
  EXPECT_EQ(read->at(0)[1].line, 3);
  EXPECT_EQ(read->at(7)[0].line, 5);
}

TEST(VisionPoints, RefusesBadLinesNamingFileLineAndReason) {
  EXPECT_NE(error_of("frame,x,y\n0,1,2\n").find(":1: the header must be frame,x,y,certain"),
            std::string::npos);
  const std::string wrong_columns = error_of("frame,x,y,certain\n0,1,2,1\n3,4,5\n");
  EXPECT_NE(wrong_columns.find("throng_points_bad.csv:3: 3 fields, expected 4"), std::string::npos)
      << wrong_columns;
  EXPECT_NE(error_of("frame,x,y,certain\n0,-1,2,1\n").find(":2: coordinates must be >= 0"),
            std::string::npos);
  EXPECT_NE(error_of("frame,x,y,certain\n0,a,2,1\n").find(":2: field 2 is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("frame,x,y,certain\n-3,1,2,1\n").find(":2: frame must be a whole number"),
            std::string::npos);
  EXPECT_NE(error_of("frame,x,y,certain\n1.5,1,2,1\n").find(":2: frame must be a whole number"),
            std::string::npos);
  EXPECT_NE(error_of("frame,x,y,certain\n1,1,2,2\n").find(":2: certain must be 0 or 1"),
            std::string::npos);
  EXPECT_NE(error_of("").find("no labels"), std::string::npos);
}

TEST(VisionPoints, LabelsBeyondTheClipOrImageAreRefused) {
  tv::HeadLabels labels;
  labels[3].push_back(tv::HeadLabel{{5, 5}, true, 4});
  EXPECT_TRUE(tv::check_head_labels(labels, "l.csv", 4, cv::Size(10, 10)));
  auto beyond = tv::check_head_labels(labels, "l.csv", 3, cv::Size(10, 10));
  ASSERT_FALSE(beyond);
  EXPECT_EQ(beyond.error().message, "l.csv:4: frame 3 is beyond the clip (3 frames)");
  EXPECT_FALSE(tv::check_head_labels(labels, "l.csv", 4, cv::Size(5, 10)));
}

TEST(VisionPoints, NearestPairsFirstOneToOneWithinTheRadius) {
  tv::PointAccumulator acc(10);
  // Point (12, 0) is nearer label (10, 0) than (0, 0) is: greedy nearest-first gives it to
  // (10, 0), and (0, 0) then takes (3, 0); the far point (50, 50) is a false positive.
  const std::vector<tv::HeadLabel> labels{label(0, 0), label(10, 0), label(100, 100)};
  const std::vector<cv::Point2f> points{{3, 0}, {12, 0}, {50, 50}};
  acc.add_frame(labels, points);
  const tv::PointScore s = acc.summary();
  EXPECT_EQ(s.true_positives, 2);
  EXPECT_EQ(s.false_positives, 1);
  EXPECT_EQ(s.false_negatives, 1);
  EXPECT_DOUBLE_EQ(s.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.match_error_px, 2.5);
  EXPECT_DOUBLE_EQ(s.count_mae, 0.0);  // 3 reported, 3 certain
}

TEST(VisionPoints, DoubtfulLabelsCountNeitherWay) {
  tv::PointAccumulator acc(10);
  const std::vector<tv::HeadLabel> labels{label(0, 0), label(50, 0, false), label(90, 0, false)};
  // One point on the certain label, one on a doubtful one, one far away.
  acc.add_frame(labels, std::vector<cv::Point2f>{{1, 0}, {51, 0}, {0, 80}});
  tv::PointScore s = acc.summary();
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.false_positives, 1);  // only the far point: the doubtful match costs nothing
  EXPECT_EQ(s.false_negatives, 0);  // the unmatched doubtful label is no miss
  // |3 reported - 1 certain| = 2, less one per doubtful label (2): 0.
  EXPECT_DOUBLE_EQ(s.count_mae, 0.0);
  // A second frame: nobody reported, two certain and one doubtful label: count error 2 - 1.
  acc.add_frame(std::vector<tv::HeadLabel>{label(0, 0), label(20, 0), label(40, 0, false)}, {});
  s = acc.summary();
  EXPECT_EQ(s.labelled_frames, 2);
  EXPECT_EQ(s.false_negatives, 2);
  EXPECT_DOUBLE_EQ(s.count_mae, 0.5);
  EXPECT_DOUBLE_EQ(s.mean_certain, 1.5);
}

TEST(VisionPoints, HeadPointsOfConfirmedTracksOnly) {
  tv::TrackSet set;
  set.frame_index = 4;
  tv::Track a;
  a.id = 2;
  a.state = tv::TrackState::Confirmed;
  a.head_point = {10.25f, 20};
  a.image_point = {0, 0};
  tv::Track b = a;
  b.id = 3;
  b.state = tv::TrackState::Tentative;
  set.tracks = {a, b};
  const auto points = tv::confirmed_head_points(set);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0], cv::Point2f(10.25f, 20));
  std::ostringstream out;
  tv::write_head_points(out, set);
  EXPECT_EQ(out.str(), "4,2,10.2,20.0\n");
}
