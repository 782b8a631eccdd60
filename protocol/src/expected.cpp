// Drop reason names: stable snake_case strings for status lines, ServerStats readers and logs.

#include "throng/protocol/expected.hpp"

#include <array>

namespace throng::protocol {

namespace {
constexpr std::array<std::string_view, kDropCount> kNames = {
    "truncated",       "oversized",   "bad_type",      "bad_value",     "bad_version",
    "bad_mac",         "bad_token",   "expired_token", "wrong_address", "replayed",
    "unknown_session", "no_baseline", "not_allowed",   "not_vision",
};
}  // namespace

std::string_view drop_name(Drop reason) {
  const auto i = static_cast<size_t>(reason);
  return i < kNames.size() ? kNames[i] : std::string_view("unknown");
}

}  // namespace throng::protocol
