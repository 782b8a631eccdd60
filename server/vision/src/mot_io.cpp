#include "throng/vision/mot_io.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "csv_numbers.hpp"

namespace throng::vision {

Result<MotFrames> read_mot_file(const std::filesystem::path& file, double world_to_metres) {
  std::ifstream in(file);
  if (!in) return Error{ErrorCode::NotFound, fmt::format("{}: cannot open", file.string())};
  MotFrames frames;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    size_t bad_field = 0;
    const std::vector<double> fields = detail::parse_number_fields(line, &bad_field);
    if (bad_field != 0) {
      return Error{ErrorCode::BadInput, fmt::format("{}:{}: field {} is not a number",
                                                    file.string(), line_no, bad_field)};
    }
    if (fields.size() < 6) {
      return Error{ErrorCode::BadInput,
                   fmt::format("{}:{}: {} fields, MOTChallenge lines have at least 6 "
                               "(frame,id,x,y,w,h)",
                               file.string(), line_no, fields.size())};
    }
    const bool whole = fields[0] == std::floor(fields[0]) && fields[1] == std::floor(fields[1]);
    if (!whole || fields[0] < 1 || fields[0] > 1e9 || fields[1] < 0 || fields[1] > 4294967295.0 ||
        fields[4] < 0 || fields[5] < 0) {
      return Error{ErrorCode::BadInput,
                   fmt::format("{}:{}: frame must be a whole number in [1, 1e9], id a whole "
                               "number in [0, 2^32), width and height >= 0",
                               file.string(), line_no)};
    }
    // MOTChallenge ground truth marks objects to ignore with conf 0 (the synthetic camera
    // writes 0 for people out of view); -1 means "no confidence given" and counts.
    if (fields.size() >= 7 && fields[6] == 0) continue;
    EvalObject o;
    o.id = static_cast<uint32_t>(fields[1]);
    o.box = cv::Rect2f(static_cast<float>(fields[2]), static_cast<float>(fields[3]),
                       static_cast<float>(fields[4]), static_cast<float>(fields[5]));
    const bool no_world = fields.size() >= 9 && fields[7] == -1 && fields[8] == -1;
    if (fields.size() >= 9 && !no_world) {
      o.floor = cv::Point2f(static_cast<float>(fields[7] * world_to_metres),
                            static_cast<float>(fields[8] * world_to_metres));
    } else {
      o.floor = cv::Point2f(std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::quiet_NaN());  // never within a gate
    }
    frames[static_cast<int64_t>(fields[0]) - 1].push_back(o);
  }
  return frames;
}

void write_mot_tracks(std::ostream& out, const TrackSet& tracks) {
  for (const Track& t : tracks.tracks) {
    if (t.state != TrackState::Confirmed) continue;
    out << fmt::format("{},{},{:.2f},{:.2f},{:.2f},{:.2f},{:.3f},{:.3f},{:.3f},0\n",
                       tracks.frame_index + 1, t.id, t.box.x, t.box.y, t.box.width, t.box.height,
                       t.confidence, t.floor.x, t.floor.y);
  }
}

}  // namespace throng::vision
