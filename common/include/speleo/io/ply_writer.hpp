#pragma once
/// @file ply_writer.hpp
/// @brief Writes point clouds as binary little-endian PLY (float x y z, optional uchar red green blue).

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "speleo/sensors/depth_image.hpp"

namespace speleo::io {

/// @brief Per-point colour, red green blue.
using Rgb = std::array<std::uint8_t, 3>;

/// @brief Writes @p cloud to @p path as a binary_little_endian PLY with one `vertex` element (float x y z,
/// plus uchar red green blue when @p colours is given), atomically (temp file, fsync, rename).
/// Points are written as given, non-finite ones included.
/// @throws std::invalid_argument when @p colours is given but its size differs from the cloud's;
///         std::runtime_error naming the file when writing fails.
void write_ply(const std::filesystem::path& path, const sensors::PointCloud& cloud,
               const std::vector<Rgb>* colours = nullptr);

/// @brief The bytes write_ply() would write (exposed for tests and for callers that stream elsewhere).
[[nodiscard]] std::string encode_ply(const sensors::PointCloud& cloud,
                                     const std::vector<Rgb>* colours = nullptr);

}  // namespace speleo::io
