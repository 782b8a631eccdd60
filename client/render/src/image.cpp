#include "throng/render/image.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include "throng/render/frame.hpp"

namespace throng::render {

void write_png(const std::string& path, int width, int height, std::span<const uint8_t> rgb) {
  if (width < 1 || height < 1 || width > 65535 || height > 65535)
    throw RenderError("PNG " + path + ": size " + std::to_string(width) + "x" +
                      std::to_string(height) + " out of range");
  const std::size_t expected =
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
  if (rgb.size() != expected)
    throw RenderError("PNG " + path + ": " + std::to_string(rgb.size()) + " bytes for " +
                      std::to_string(width) + "x" + std::to_string(height) + " RGB (want " +
                      std::to_string(expected) + ")");
  if (stbi_write_png(path.c_str(), width, height, 3, rgb.data(), width * 3) == 0)
    throw RenderError("PNG " + path + ": cannot write the file");
}

}  // namespace throng::render
