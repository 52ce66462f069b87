#pragma once
/// @file cloud_sources.hpp
/// @brief Internal to io_pcl: one loader per cloud format. No PCL include here: PCL types are only
/// forward-declared so that this header stays cheap.

#include <filesystem>

#include <Eigen/Core>

#include "speleo/sensors/depth_image.hpp"

namespace pcl {
struct PCLPointCloud2;
}  // namespace pcl

namespace speleo::io::detail {

/// A cloud as read from a file, before range limits and validity checks.
struct LoadedCloud {
  sensors::OrganisedCloud cloud;
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();  ///< the file's viewpoint, where it has one
};

/// PCD (ascii, binary, binary_compressed): header checked for consistency, then the body decoded by Speleo
/// (pcd_body.hpp) strictly, without PCL's reader.
/// @throws ReadError
[[nodiscard]] LoadedCloud load_pcd(const std::filesystem::path& path);

/// PLY (ascii, binary): header checked (a `vertex` element with x y z), then PCL. @throws ReadError
[[nodiscard]] LoadedCloud load_ply(const std::filesystem::path& path);

/// Copies the float (or double) x y z fields of a PCL blob into an organised cloud (layout kept).
/// @throws ReadError naming @p path when a field is missing or not floating point, or the blob's sizes
///         disagree.
[[nodiscard]] sensors::OrganisedCloud from_pcl_blob(const pcl::PCLPointCloud2& blob,
                                                    const std::filesystem::path& path);

}  // namespace speleo::io::detail
