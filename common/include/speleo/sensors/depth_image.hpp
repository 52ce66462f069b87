#pragma once
/// @file depth_image.hpp
/// @brief A depth image in metres and point clouds in the sensor frame.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace speleo::sensors {

/// Points, one Eigen::Vector3f each (12 bytes, no alignment requirement).
using PointCloud = std::vector<Eigen::Vector3f>;

/// @brief Row-major depth image; depth along the optical axis in metres. 0 or NaN marks "no return".
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;  ///< width * height values, row by row

  [[nodiscard]] float at(int u, int v) const { return depth_m[static_cast<std::size_t>(v) * width + u]; }
  [[nodiscard]] float& at(int u, int v) { return depth_m[static_cast<std::size_t>(v) * width + u]; }
  [[nodiscard]] std::size_t valid_count() const;
};

/// @brief A cloud that keeps the image layout (width * height points; NaN points are "no return").
struct OrganisedCloud {
  int width = 0;
  int height = 0;
  PointCloud points;

  [[nodiscard]] bool organised() const { return height > 1; }
  /// The finite points only.
  [[nodiscard]] PointCloud valid_points() const;
};

/// Keeps every @p step-th pixel in u and v (a decimation, e.g. 640x480 -> 320x240 for step 2).
[[nodiscard]] DepthImage decimate(const DepthImage& image, int step);
[[nodiscard]] OrganisedCloud decimate(const OrganisedCloud& cloud, int step);

}  // namespace speleo::sensors
