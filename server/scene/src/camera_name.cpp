#include "throng/scene/camera_name.hpp"

#include <cstdint>

namespace throng::scene {

namespace {

// FNV-1a: stable across runs, hosts and library versions, unlike std::hash.
uint32_t fnv1a(std::string_view s) {
  uint32_t h = 2166136261u;
  for (const char c : s) {
    h ^= static_cast<uint8_t>(c);
    h *= 16777619u;
  }
  return h;
}

// The URI without "user:password@" in its authority: a name is shown to operators and logged.
std::string without_credentials(std::string_view uri) {
  const size_t scheme_end = uri.find("://");
  if (scheme_end == std::string_view::npos) return std::string(uri);
  const size_t authority = scheme_end + 3;
  const size_t authority_end = uri.find_first_of("/?#", authority);
  const std::string_view host_part = uri.substr(authority, authority_end - authority);
  const size_t at = host_part.rfind('@');
  if (at == std::string_view::npos) return std::string(uri);
  return std::string(uri.substr(0, authority)) + std::string(uri.substr(authority + at + 1));
}

}  // namespace

std::string default_camera_name(size_t index) {
  return "camera-" + std::to_string(index);
}

std::string camera_name_from_uri(std::string_view uri) {
  std::string text = without_credentials(uri);
  if (const size_t query = text.find('?'); query != std::string::npos) text.resize(query);
  std::string name;
  for (const char c : text) {
    if (c != '-' && is_camera_name(std::string_view(&c, 1))) {
      name += c;
    } else if (!name.empty() && name.back() != '-') {
      name += '-';
    }
  }
  while (!name.empty() && name.back() == '-') name.pop_back();
  if (name.empty()) return default_camera_name(0);
  if (name.size() > kMaxCameraNameBytes) {
    std::string mark = "-";
    const uint32_t h = fnv1a(text);
    for (int shift = 28; shift >= 0; shift -= 4) mark += "0123456789abcdef"[(h >> shift) & 0xF];
    name.resize(kMaxCameraNameBytes - mark.size());
    while (!name.empty() && name.back() == '-') name.pop_back();
    name += mark;
  }
  return name;
}

}  // namespace throng::scene
