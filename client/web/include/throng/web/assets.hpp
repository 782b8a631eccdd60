#pragma once
// The browser spectator's files (client/web: index.html, spectator.mjs, throng-protocol.mjs),
// embedded into the server at build time so `--http PORT` serves them with no files on disk
// and no build step for the page. docs/spectator.md describes the page.

#include <span>
#include <string_view>

namespace throng::web {

// One file the HTTP server serves as is: GET `path` answers `body` with `content_type`.
// The bytes live in static storage for the program's lifetime.
struct Asset {
  std::string_view path;          // absolute URL path, e.g. "/" or "/spectator.mjs"
  std::string_view content_type;  // e.g. "text/html; charset=utf-8"
  std::string_view body;
};

// Every asset, in a fixed order, paths unique; "/" is the page.
std::span<const Asset> assets();

}  // namespace throng::web
