#pragma once
// Head points labelled by hand on real frames, and how well reported people match them.
//
// Label file: CSV with the header `frame,x,y,certain` and one line per person per labelled
// frame: 0-based frame index in decode order, the head's centre in image pixels, and 1 for a
// certain person or 0 for a doubtful one (content/eval/README.md says who counts).
//
// Scoring, per labelled frame: reported head points and labels are matched one to one within a
// radius (3 % of the frame width by default), nearest pairs first. A match to a doubtful label
// counts neither way; a doubtful label left unmatched is not a miss. Count error per frame:
// |reported - certain labels|, less one for each doubtful label, at least 0.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <span>
#include <vector>

#include <opencv2/core/types.hpp>

#include "throng/vision/error.hpp"
#include "throng/vision/tracks.hpp"

namespace throng::vision {

struct HeadLabel {
  cv::Point2f point;  // image pixels
  bool certain = true;
  int line = 0;  // line in the label file, for messages
};
using HeadLabels = std::map<int64_t, std::vector<HeadLabel>>;  // by 0-based frame

// A bad line (wrong column count, a field that is not a number, a negative coordinate or frame,
// `certain` other than 0 or 1) is BadInput naming the file, the line and the reason.
Result<HeadLabels> read_head_labels(const std::filesystem::path& file);
// BadInput naming the file and line of the first label on a frame at or beyond `frames`, or
// outside an image of `size`.
Status check_head_labels(const HeadLabels& labels, const std::filesystem::path& file,
                         int64_t frames, cv::Size size);

struct PointScore {
  int64_t labelled_frames = 0;
  int64_t true_positives = 0, false_positives = 0, false_negatives = 0;
  double precision = 0, recall = 0, f1 = 0;
  double count_mae = 0;       // mean per labelled frame of the count error above
  double mean_certain = 0;    // certain labels per labelled frame
  double match_error_px = 0;  // mean distance of matched pairs (certain labels)
};

class PointAccumulator {
public:
  explicit PointAccumulator(double radius_px) : radius_px_(radius_px) {}
  void add_frame(std::span<const HeadLabel> labels, std::span<const cv::Point2f> reported);
  [[nodiscard]] PointScore summary() const;

private:
  double radius_px_;
  PointScore totals_;
  double count_error_sum_ = 0, certain_sum_ = 0, match_error_sum_ = 0;
};

// The head points of a track set's confirmed people.
std::vector<cv::Point2f> confirmed_head_points(const TrackSet& tracks);
// `frame,id,x,y` lines, one per confirmed person (frame 0-based); the header is the caller's.
void write_head_points(std::ostream& out, const TrackSet& tracks);

}  // namespace throng::vision
