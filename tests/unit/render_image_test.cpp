// PNG files: what is written reads back (stb_image), bad sizes and paths are errors.

#include <gtest/gtest.h>

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <unistd.h>

#include <filesystem>
#include <vector>

#include "throng/render/image.hpp"

namespace throng::render {
namespace {

namespace fs = std::filesystem;

TEST(RenderImage, PngReadsBackAsWritten) {
  const int w = 37, h = 11;  // odd: rows are not 4-byte aligned
  std::vector<uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>(i * 31 + i / 7);
  const fs::path p =
      fs::temp_directory_path() / ("throng_render_" + std::to_string(::getpid()) + ".png");
  write_png(p.string(), w, h, rgb);
  int rw = 0, rh = 0, channels = 0;
  unsigned char* back = stbi_load(p.string().c_str(), &rw, &rh, &channels, 3);
  ASSERT_NE(back, nullptr);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  EXPECT_TRUE(std::equal(rgb.begin(), rgb.end(), back));
  stbi_image_free(back);
  fs::remove(p);
}

TEST(RenderImage, BadSizeOrPathIsAnError) {
  std::vector<uint8_t> rgb(12);
  EXPECT_THROW(write_png("/tmp/x.png", 3, 2, rgb), RenderError);  // wants 18 bytes
  EXPECT_THROW(write_png("/tmp/x.png", 0, 4, rgb), RenderError);
  try {
    write_png("/nonexistent/dir/x.png", 2, 2, rgb);
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace throng::render
