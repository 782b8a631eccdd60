// throng::paths: content found from the working directory, $THRONG_CONTENT_DIR, an installed
// share/throng and the source tree, in that order.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "throng/paths/content_dir.hpp"

namespace fs = std::filesystem;
using throng::paths::content_roots;
using throng::paths::describe_search;
using throng::paths::find_content;

namespace {

// A fresh directory per test, removed afterwards, and the working directory while it runs (so
// that the repository's content/ is not found as a relative path from where the test started).
class ContentDirTest : public ::testing::Test {
protected:
  void SetUp() override {
    cwd_ = fs::current_path();
    base_ = fs::temp_directory_path() /
            ("throng_paths_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(base_);
    fs::create_directories(base_);
    fs::current_path(base_);
  }
  void TearDown() override {
    fs::current_path(cwd_);
    ::unsetenv(throng::paths::kContentDirEnv);
    std::error_code ec;
    fs::remove_all(base_, ec);
  }
  fs::path touch(const fs::path& relative, const std::string& text = "{}") {
    const fs::path file = base_ / relative;
    fs::create_directories(file.parent_path());
    std::ofstream(file) << text;
    return file;
  }
  fs::path cwd_;
  fs::path base_;
};

TEST_F(ContentDirTest, FirstRootHoldingTheFileWins) {
  const fs::path a = base_ / "a";
  const fs::path b = base_ / "b";
  touch("b/scenes/only_b.json");
  touch("a/scenes/both.json");
  touch("b/scenes/both.json");
  const std::vector<fs::path> roots{a, b};
  EXPECT_EQ(find_content("scenes/both.json", roots), a / "scenes/both.json");
  EXPECT_EQ(find_content("scenes/only_b.json", roots), b / "scenes/only_b.json");
  EXPECT_EQ(find_content("scenes/nowhere.json", roots), std::nullopt);
}

TEST_F(ContentDirTest, RepositoryStyleNamesResolveInAnInstalledRoot) {
  const fs::path share = base_ / "usr/share/throng";
  touch("usr/share/throng/scenes/plaza.json");
  const std::vector<fs::path> roots{share};
  // The server's default is written as in the repository; an installed root has no content/.
  EXPECT_EQ(find_content("content/scenes/plaza.json", roots), share / "scenes/plaza.json");
  EXPECT_EQ(find_content("./content/scenes/plaza.json", roots), share / "scenes/plaza.json");
  EXPECT_EQ(find_content("content", roots), std::nullopt);
  EXPECT_EQ(find_content("", roots), std::nullopt);
}

TEST_F(ContentDirTest, APathThatExistsAsGivenWinsOverEveryRoot) {
  const fs::path root = base_ / "root";
  touch("root/scenes/x.json");
  const fs::path mine = touch("mine/scenes/x.json");
  const std::vector<fs::path> roots{root};
  EXPECT_EQ(find_content(mine, roots), mine);
  // An absolute path that does not exist is not looked up in the roots.
  EXPECT_EQ(find_content(base_ / "gone/scenes/x.json", roots), std::nullopt);
}

TEST_F(ContentDirTest, EnvironmentRootComesFirstAndMissingRootsAreLeftOut) {
  touch("env/models/head-slbp.json");
  ASSERT_EQ(::setenv(throng::paths::kContentDirEnv, (base_ / "env").c_str(), 1), 0);
  const std::vector<fs::path> roots = content_roots();
  ASSERT_FALSE(roots.empty());
  EXPECT_EQ(roots.front(), base_ / "env");
  EXPECT_EQ(find_content("content/models/head-slbp.json"), base_ / "env/models/head-slbp.json");
  for (const fs::path& r : roots) EXPECT_TRUE(fs::is_directory(r)) << r;
  EXPECT_NE(describe_search(roots).find((base_ / "env").string()), std::string::npos);

  ASSERT_EQ(::setenv(throng::paths::kContentDirEnv, (base_ / "missing").c_str(), 1), 0);
  for (const fs::path& r : content_roots()) EXPECT_NE(r, base_ / "missing");
}

// A test binary is never installed, so the source tree's content/ is its last root and the
// shipped files resolve from any working directory.
TEST_F(ContentDirTest, SourceTreeIsTheLastRoot) {
  const std::vector<fs::path> roots = content_roots();
  ASSERT_FALSE(roots.empty());
  EXPECT_EQ(roots.back(), (fs::path{THRONG_SOURCE_DIR} / "content").lexically_normal());
  const auto plaza = find_content("content/scenes/plaza.json");
  ASSERT_TRUE(plaza.has_value());
  EXPECT_EQ(*plaza, roots.back() / "scenes/plaza.json");
}

}  // namespace
