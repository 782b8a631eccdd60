#pragma once
// A synthetic camera's options from their URI form, failing the test that gives bad ones.
#include <string_view>

#include <gtest/gtest.h>

#include "throng/vision/synthetic.hpp"

namespace throng::test {

inline vision::SyntheticConfig synthetic_config(std::string_view opts) {
  auto r = vision::parse_synthetic_options(opts);
  EXPECT_TRUE(r.has_value()) << opts << ": " << (r ? "" : r.error().message);
  return r ? *r : vision::SyntheticConfig{};
}

}  // namespace throng::test
