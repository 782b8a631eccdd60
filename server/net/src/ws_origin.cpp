#include "ws_origin.hpp"

#include <algorithm>
#include <cctype>

namespace throng::net::detail {

namespace {

bool same_text(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '/')) s.remove_suffix(1);
  return s;
}

}  // namespace

bool origin_allowed(std::string_view origin, std::string_view host,
                    const std::vector<std::string>& allowed) {
  origin = trim(origin);
  if (origin.empty()) return true;  // not a browser page
  for (const std::string& a : allowed) {
    if (a == "*" || same_text(trim(a), origin)) return true;
  }
  // Same origin: the authority after "scheme://" is the Host the page was loaded from. An
  // opaque origin ("null": a sandboxed frame, a file) has none and matches no Host.
  const size_t sep = origin.find("://");
  if (sep == std::string_view::npos) return false;
  const std::string_view authority = origin.substr(sep + 3);
  host = trim(host);
  return !host.empty() && same_text(authority, host);
}

}  // namespace throng::net::detail
