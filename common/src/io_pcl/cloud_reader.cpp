#include "speleo/io/cloud_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>

#include "cloud_sources.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

sensors::OrganisedCloud read_depth_as_cloud(const std::filesystem::path& path,
                                            const CloudReadOptions& options) {
  if (!options.camera) throw ReadError(path, "a depth PNG needs camera intrinsics (--camera)");
  const sensors::DepthImage depth = read_depth_png(path, options.depth_scale);
  const sensors::CameraIntrinsics& k = *options.camera;
  if (depth.width != k.width || depth.height != k.height) {
    throw ReadError(path, "size: the depth image is " + std::to_string(depth.width) + "x" +
                              std::to_string(depth.height) + " but the camera is " + std::to_string(k.width) +
                              "x" + std::to_string(k.height));
  }
  try {
    const sensors::PinholeCamera camera(k);
    sensors::OrganisedCloud cloud = camera.to_organised_cloud(depth);
    for (auto& p : cloud.points) {
      if (p.allFinite() && p.z() > options.max_range) p.setConstant(kNaN);
    }
    return cloud;
  } catch (const std::invalid_argument& e) {
    throw ReadError(path, e.what());
  }
}

// Marks non-finite points and points beyond max_range (Euclidean, from the file's viewpoint) as NaN.
void apply_range(sensors::OrganisedCloud& cloud, const Eigen::Vector3f& origin, double max_range) {
  for (auto& p : cloud.points) {
    if (!p.allFinite() || static_cast<double>((p - origin).norm()) > max_range) p.setConstant(kNaN);
  }
}

}  // namespace

sensors::OrganisedCloud read_cloud(const std::filesystem::path& path, const CloudReadOptions& options) {
  if (std::isnan(options.max_range) || options.max_range <= 0.0) {
    throw ReadError(path,
                    "max_range: must be a positive number (got " + std::to_string(options.max_range) + ")");
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ReadError(path, "file not found");
  if (std::filesystem::is_directory(path, ec)) throw ReadError(path, "is a folder, not a file");
  if (!std::filesystem::is_regular_file(path, ec)) throw ReadError(path, "is not a regular file");

  const std::string ext = lower_extension(path);
  sensors::OrganisedCloud cloud;
  if (ext == ".pcd" || ext == ".ply") {
    detail::LoadedCloud loaded = ext == ".pcd" ? detail::load_pcd(path) : detail::load_ply(path);
    cloud = std::move(loaded.cloud);
    apply_range(cloud, loaded.sensor_origin, options.max_range);
  } else if (ext == ".png") {
    cloud = read_depth_as_cloud(path, options);
  } else {
    throw ReadError(path, "extension: unknown '" + ext + "' (expected .pcd, .ply or a 16-bit depth .png)");
  }

  const auto valid =
      std::count_if(cloud.points.begin(), cloud.points.end(), [](const auto& p) { return p.allFinite(); });
  if (valid == 0) {
    throw ReadError(path, "no valid points (" + std::to_string(cloud.points.size()) +
                              " points, none finite and within max_range)");
  }
  return cloud;
}

}  // namespace speleo::io
