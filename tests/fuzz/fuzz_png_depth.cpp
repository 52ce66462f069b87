/// @file fuzz_png_depth.cpp
/// @brief speleo::io::read_depth_png on arbitrary file contents: a depth image of width x height finite or
/// NaN values, or io::ReadError.

#include <cmath>

#include "fuzz_support.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("input.png", data, size);
  try {
    const speleo::sensors::DepthImage img = speleo::io::read_depth_png(path, 1000.0);
    if (img.width <= 0 || img.height <= 0 ||
        img.depth_m.size() != static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height))
      speleo::fuzz::fail("image size does not match its values");
    for (float d : img.depth_m)
      if (std::isinf(d) || d < 0.0f) speleo::fuzz::fail("a depth that is infinite or negative");
  } catch (const speleo::io::ReadError&) {
  }
  return 0;
}
