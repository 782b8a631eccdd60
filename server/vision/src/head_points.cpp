#include "throng/vision/head_points.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <ostream>
#include <string>
#include <tuple>

#include <fmt/format.h>

#include "csv_numbers.hpp"

namespace throng::vision {

namespace {

Error bad_line(const std::filesystem::path& file, int line, std::string_view why) {
  return Error{ErrorCode::BadInput, fmt::format("{}:{}: {}", file.string(), line, why)};
}

}  // namespace

Result<HeadLabels> read_head_labels(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return Error{ErrorCode::NotFound, fmt::format("{}: cannot open", file.string())};
  HeadLabels labels;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {
      header_seen = true;
      if (line != "frame,x,y,certain")
        return bad_line(file, line_no, "the header must be frame,x,y,certain");
      continue;
    }
    size_t bad_field = 0;
    const std::vector<double> f = detail::parse_number_fields(line, &bad_field);
    if (bad_field != 0)
      return bad_line(file, line_no, fmt::format("field {} is not a number", bad_field));
    if (f.size() != 4)
      return bad_line(file, line_no,
                      fmt::format("{} fields, expected 4 (frame,x,y,certain)", f.size()));
    if (f[0] < 0 || f[0] != std::floor(f[0]) || f[0] > 1e9)
      return bad_line(file, line_no, "frame must be a whole number >= 0");
    if (f[1] < 0 || f[2] < 0) return bad_line(file, line_no, "coordinates must be >= 0");
    if (f[3] != 0 && f[3] != 1) return bad_line(file, line_no, "certain must be 0 or 1");
    labels[static_cast<int64_t>(f[0])].push_back(
        HeadLabel{{static_cast<float>(f[1]), static_cast<float>(f[2])}, f[3] == 1, line_no});
  }
  if (!header_seen) return Error{ErrorCode::BadInput, fmt::format("{}: no labels", file.string())};
  return labels;
}

Status check_head_labels(const HeadLabels& labels, const std::filesystem::path& file,
                         int64_t frames, cv::Size size) {
  for (const auto& [frame, list] : labels) {
    for (const HeadLabel& l : list) {
      if (frame >= frames) {
        return bad_line(file, l.line,
                        fmt::format("frame {} is beyond the clip ({} frames)", frame, frames));
      }
      if (l.point.x >= static_cast<float>(size.width) ||
          l.point.y >= static_cast<float>(size.height)) {
        return bad_line(file, l.line,
                        fmt::format("({}, {}) is outside the {}x{} image", l.point.x, l.point.y,
                                    size.width, size.height));
      }
    }
  }
  return Ok{};
}

void PointAccumulator::add_frame(std::span<const HeadLabel> labels,
                                 std::span<const cv::Point2f> reported) {
  // Every pair within the radius, nearest first; each label and point is used once.
  std::vector<std::tuple<float, size_t, size_t>> pairs;
  const auto r2 = static_cast<float>(radius_px_ * radius_px_);
  for (size_t i = 0; i < labels.size(); ++i) {
    for (size_t j = 0; j < reported.size(); ++j) {
      const cv::Point2f d = labels[i].point - reported[j];
      const float d2 = d.dot(d);
      if (d2 <= r2) pairs.emplace_back(d2, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> label_used(labels.size()), point_used(reported.size());
  int64_t tp = 0, doubtful_matched = 0;
  for (const auto& [d2, i, j] : pairs) {
    if (label_used[i] || point_used[j]) continue;
    label_used[i] = point_used[j] = true;
    if (labels[i].certain) {
      ++tp;
      match_error_sum_ += std::sqrt(static_cast<double>(d2));
    } else {
      ++doubtful_matched;
    }
  }
  const auto certain = static_cast<int64_t>(
      std::count_if(labels.begin(), labels.end(), [](const HeadLabel& l) { return l.certain; }));
  const auto doubtful = static_cast<int64_t>(labels.size()) - certain;
  const auto n = static_cast<int64_t>(reported.size());
  totals_.labelled_frames += 1;
  totals_.true_positives += tp;
  totals_.false_negatives += certain - tp;
  totals_.false_positives += n - tp - doubtful_matched;
  count_error_sum_ += static_cast<double>(std::max<int64_t>(0, std::abs(n - certain) - doubtful));
  certain_sum_ += static_cast<double>(certain);
}

PointScore PointAccumulator::summary() const {
  PointScore s = totals_;
  const double tp = static_cast<double>(s.true_positives);
  const double fp = static_cast<double>(s.false_positives);
  const double fn = static_cast<double>(s.false_negatives);
  s.precision = tp + fp > 0 ? tp / (tp + fp) : 1.0;
  s.recall = tp + fn > 0 ? tp / (tp + fn) : 1.0;
  s.f1 = tp + fp + fn > 0 ? 2 * tp / (2 * tp + fp + fn) : 1.0;
  if (s.labelled_frames > 0) {
    s.count_mae = count_error_sum_ / static_cast<double>(s.labelled_frames);
    s.mean_certain = certain_sum_ / static_cast<double>(s.labelled_frames);
  }
  s.match_error_px = s.true_positives > 0 ? match_error_sum_ / tp : 0.0;
  return s;
}

std::vector<cv::Point2f> confirmed_head_points(const TrackSet& tracks) {
  std::vector<cv::Point2f> out;
  for (const Track& t : tracks.tracks)
    if (t.state == TrackState::Confirmed) out.push_back(t.head_point);
  return out;
}

void write_head_points(std::ostream& out, const TrackSet& tracks) {
  for (const Track& t : tracks.tracks) {
    if (t.state != TrackState::Confirmed) continue;
    out << fmt::format("{},{},{:.1f},{:.1f}\n", tracks.frame_index, t.id, t.head_point.x,
                       t.head_point.y);
  }
}

}  // namespace throng::vision
