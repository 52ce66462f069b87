#pragma once
/// @file cloud_reader.hpp
/// @brief One entry point for point input: .pcd and .ply (through PCL), 16-bit depth .png (camera needed).
/// Implemented in the io_pcl module so that only this reader pays for PCL.

#include <filesystem>
#include <limits>
#include <optional>

#include "speleo/sensors/depth_image.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::io {

struct CloudReadOptions {
  /// Needed for depth PNGs (the image size must match); ignored for clouds.
  std::optional<sensors::CameraIntrinsics> camera;
  double depth_scale = 1000.0;  ///< PNG units per metre
  /// Points farther than this from the sensor origin (Euclidean for clouds, z for depth) become invalid.
  double max_range = std::numeric_limits<double>::infinity();
};

/// Reads a cloud; organised inputs keep their layout (invalid points are NaN).
/// @throws ReadError naming the file and the problem: missing file, unknown extension, corrupt or
///         truncated data, missing x/y/z fields, no valid point at all, a PNG without --camera, ...
[[nodiscard]] sensors::OrganisedCloud read_cloud(const std::filesystem::path& path,
                                                 const CloudReadOptions& options = {});

}  // namespace speleo::io
