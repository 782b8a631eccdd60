#include "throng/paths/content_dir.hpp"

#include <cstdlib>
#include <system_error>

namespace throng::paths {

namespace fs = std::filesystem;

namespace {

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool present(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// Linux names the running binary in /proc/self/exe whatever argv[0] says (a PATH lookup, a
// symlink, a relative start); a failure just leaves this root out.
std::optional<fs::path> executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return std::nullopt;
  return exe.parent_path();
}

// "content/scenes/x.json" → "scenes/x.json"; any other path unchanged.
fs::path without_content_prefix(const fs::path& relative) {
  auto it = relative.begin();
  if (it == relative.end() || *it != "content") return relative;
  fs::path rest;
  for (++it; it != relative.end(); ++it) rest /= *it;
  return rest;
}

}  // namespace

std::vector<fs::path> content_roots() {
  std::vector<fs::path> roots;
  auto add = [&](const fs::path& root) {
    if (root.empty() || !is_dir(root)) return;
    const fs::path normal = root.lexically_normal();
    for (const fs::path& r : roots)
      if (r == normal) return;
    roots.push_back(normal);
  };
  if (const char* env = std::getenv(kContentDirEnv); env != nullptr && *env != '\0') {
    std::error_code ec;
    const fs::path absolute = fs::absolute(env, ec);
    if (!ec) add(absolute);
  }
  bool installed = false;
  if (const auto dir = executable_dir()) {
    const fs::path share = *dir / ".." / "share" / "throng";
    installed = is_dir(share);
    add(share);
  }
  // An installed executable never reads the tree it was built from: on the build host that
  // content may be newer or older than the package's, and elsewhere the path means nothing.
  if (!installed) add(fs::path{THRONG_SOURCE_DIR} / "content");
  return roots;
}

std::optional<fs::path> find_content(const fs::path& requested, std::span<const fs::path> roots) {
  if (requested.empty()) return std::nullopt;
  if (present(requested)) return requested;
  if (requested.is_absolute()) return std::nullopt;
  const fs::path relative = without_content_prefix(requested.lexically_normal());
  if (relative.empty()) return std::nullopt;
  for (const fs::path& root : roots) {
    const fs::path candidate = root / relative;
    if (present(candidate)) return candidate;
  }
  return std::nullopt;
}

std::optional<fs::path> find_content(const fs::path& requested) {
  const std::vector<fs::path> roots = content_roots();
  return find_content(requested, roots);
}

fs::path shipped_file(const fs::path& requested) {
  const auto found = find_content(requested);
  if (!found) return requested;
  std::error_code ec;
  const fs::path absolute = fs::absolute(*found, ec);
  return ec ? *found : absolute;
}

std::string describe_search(std::span<const fs::path> roots) {
  std::string text = "the working directory";
  for (const fs::path& root : roots) text += ", " + root.string();
  return text;
}

}  // namespace throng::paths
