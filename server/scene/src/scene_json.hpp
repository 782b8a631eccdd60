#pragma once
// What the scene loader's files share (scene_loader.cpp, scene_cameras.cpp): the error every
// check throws, JSON pointer paths, and objects whose keys are checked. Private to the library.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "throng/sim/scene.hpp"

namespace throng::scene::detail {

using nlohmann::json;

struct SceneError {
  std::string path;  // JSON pointer (RFC 6901); "" is the whole document
  std::string what;
};

[[noreturn]] inline void fail(std::string path, std::string what) {
  throw SceneError{std::move(path), std::move(what)};
}

inline std::string escape_token(std::string_view token) {
  std::string out;
  out.reserve(token.size());
  for (const char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

inline std::string join(const std::string& path, std::string_view key) {
  return path + "/" + escape_token(key);
}
inline std::string join(const std::string& path, size_t index) {
  return path + "/" + std::to_string(index);
}

inline std::string dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

inline std::string quote(std::string_view s) {
  return dump(json(std::string(s)));
}

std::string read_string(const json& j, const std::string& path);

// A JSON object whose keys must all be in `allowed`: a misspelt key is an error, not a default.
class Object {
public:
  Object(const json& j, std::string path, const std::vector<std::string_view>& allowed);

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string path(std::string_view key) const { return join(path_, key); }
  [[nodiscard]] const json* find(std::string_view key) const {
    const auto it = j_.find(std::string(key));
    return it == j_.end() ? nullptr : &*it;
  }
  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }
  [[nodiscard]] const json& required(std::string_view key) const {
    const json* v = find(key);
    if (v == nullptr) fail(path(key), "required key is missing");
    return *v;
  }

private:
  const json& j_;
  std::string path_;
  std::vector<std::string> allowed_;
};

// The scene's "cameras" (docs/scenes.md, "Cameras"), each named: by its "name", or by its place
// in the list.
std::vector<sim::CameraDesc> parse_cameras(const json& j, const std::string& path);

}  // namespace throng::scene::detail
