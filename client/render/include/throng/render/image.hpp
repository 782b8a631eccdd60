#pragma once
// PNG files (stb_image_write).

#include <cstdint>
#include <span>
#include <string>

#include "throng/render/frame.hpp"  // RenderError

namespace throng::render {

// rgb: width*height*3 bytes, top row first (HeadlessContext::read_rgb). Throws RenderError
// naming the path (bad size, cannot write).
void write_png(const std::string& path, int width, int height, std::span<const uint8_t> rgb);

}  // namespace throng::render
