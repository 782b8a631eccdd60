#pragma once
// One line of comma-separated numbers, as the evaluation's text files hold them (MOTChallenge
// lines, hand-labelled head points).

#include <charconv>
#include <cmath>
#include <optional>
#include <string_view>
#include <vector>

namespace throng::vision::detail {

// A finite number filling `text` after trimming blanks; nullopt otherwise.
inline std::optional<double> parse_number(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  if (text.empty()) return std::nullopt;
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

// Every field of the line as a number; on a field that is not one, its 1-based position in
// `bad_field` and an empty result.
inline std::vector<double> parse_number_fields(std::string_view line, size_t* bad_field) {
  std::vector<double> fields;
  while (true) {
    const size_t comma = line.find(',');
    const std::optional<double> v = parse_number(line.substr(0, comma));
    if (!v) {
      *bad_field = fields.size() + 1;
      return {};
    }
    fields.push_back(*v);
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

}  // namespace throng::vision::detail
