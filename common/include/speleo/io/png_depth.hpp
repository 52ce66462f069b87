#pragma once
/// @file png_depth.hpp
/// @brief 16-bit depth PNGs (TUM: 5000 units per metre; Kinect: 1000 per metre). Value 0 = no return.

#include <filesystem>

#include "speleo/sensors/depth_image.hpp"

namespace speleo::io {

/// Reads a single-channel 16-bit PNG; depth_m = value / depth_scale.
/// @throws ReadError when the file is missing, not a PNG, truncated, not 16-bit single channel, or
///         @p depth_scale is not positive.
[[nodiscard]] sensors::DepthImage read_depth_png(const std::filesystem::path& path, double depth_scale);

/// Writes depth as a 16-bit PNG (rounded; values beyond 65535 / depth_scale or invalid become 0),
/// atomically (temp file, fsync, rename). @throws std::runtime_error naming the file.
void write_depth_png(const std::filesystem::path& path, const sensors::DepthImage& image, double depth_scale);

}  // namespace speleo::io
