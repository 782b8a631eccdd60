// The embedded page (throng::web_assets) is exactly client/web's files: every file the page
// needs is in the table, byte for byte, under the path the page asks for, with a content type
// a browser accepts for it (module scripts must be served as JavaScript).

#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "throng/web/assets.hpp"

namespace {

namespace fs = std::filesystem;
const fs::path kWebDir = fs::path(THRONG_SOURCE_DIR) / "client" / "web";

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

const throng::web::Asset* find(std::string_view path) {
  for (const auto& a : throng::web::assets()) {
    if (a.path == path) return &a;
  }
  return nullptr;
}

TEST(WebAssets, PathsAreUniqueAndTheIndexIsHtml) {
  std::set<std::string_view> seen;
  for (const auto& a : throng::web::assets()) {
    EXPECT_TRUE(seen.insert(a.path).second) << "twice: " << a.path;
    EXPECT_TRUE(a.path.starts_with("/")) << a.path;
  }
  const auto* index = find("/");
  ASSERT_NE(index, nullptr);
  EXPECT_EQ(index->content_type, "text/html; charset=utf-8");
}

TEST(WebAssets, EveryPageFileIsEmbeddedByteForByte) {
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(kWebDir)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if (ext != ".html" && ext != ".mjs") continue;
    ++files;
    std::string url(1, '/');
    if (name != "index.html") url.append(name);
    const auto* a = find(url);
    ASSERT_NE(a, nullptr) << name << " is not in client/web/CMakeLists.txt's list";
    EXPECT_EQ(a->body, read_file(entry.path())) << name;
    if (ext == ".mjs") {
      EXPECT_EQ(a->content_type, "text/javascript; charset=utf-8") << name;
    }
  }
  EXPECT_EQ(files, throng::web::assets().size()) << "an asset without a file in client/web";
}

// The modules a page file names: 'x.mjs' after "./" or "/" inside quotes ("./x.mjs" in an
// import or a script tag; "/x.mjs", absolute, would break behind a path-prefix proxy).
struct ModuleRef {
  std::string name;
  bool relative = false;
};
std::vector<ModuleRef> module_refs(std::string_view body) {
  std::vector<ModuleRef> out;
  const auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '_';
  };
  for (size_t at = body.find(".mjs"); at != std::string_view::npos;
       at = body.find(".mjs", at + 1)) {
    const size_t end = at + 4;
    if (end >= body.size() || (body[end] != '\'' && body[end] != '"')) continue;
    size_t start = at;
    while (start > 0 && name_char(body[start - 1])) --start;
    if (start == at || start == 0 || body[start - 1] != '/') continue;
    size_t q = start - 1;
    const bool relative = q > 0 && body[q - 1] == '.';
    if (relative) --q;
    if (q == 0 || body[q - 1] != body[end]) continue;
    out.push_back({std::string(body.substr(start, end - start)), relative});
  }
  return out;
}

TEST(WebAssets, ThePageLoadsOnlyEmbeddedModules) {
  size_t refs = 0;
  for (const auto& a : throng::web::assets()) {
    for (const auto& ref : module_refs(a.body)) {
      ++refs;
      std::string url(1, '/');
      url.append(ref.name);
      EXPECT_NE(find(url), nullptr) << a.path << " loads " << url;
      // The page may be served under a prefix (docs/spectator.md): it names its modules
      // relative to itself.
      EXPECT_TRUE(ref.relative) << a.path << " names " << url << " absolutely, not ./" << ref.name;
    }
  }
  EXPECT_GE(refs, 3u);  // index.html → spectator.mjs → its two modules
}

}  // namespace
