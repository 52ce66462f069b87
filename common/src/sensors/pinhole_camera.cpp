#include "speleo/sensors/pinhole_camera.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace speleo::sensors {
namespace {
void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("camera: ") + field + " " + what);
}
}  // namespace

void CameraIntrinsics::validate() const {
  require(std::isfinite(fx) && fx > 0.0, "fx", "must be a positive number");
  require(std::isfinite(fy) && fy > 0.0, "fy", "must be a positive number");
  require(std::isfinite(cx), "cx", "must be finite");
  require(std::isfinite(cy), "cy", "must be finite");
  require(width > 0 && width <= 16384, "width", "must be in 1..16384");
  require(height > 0 && height <= 16384, "height", "must be in 1..16384");
  require(std::isfinite(min_range) && min_range >= 0.0, "min_range", "must be >= 0");
  require(std::isfinite(max_range) && max_range > min_range, "max_range", "must exceed min_range");
}

CameraIntrinsics CameraIntrinsics::decimated(int step) const {
  if (step < 1) throw std::invalid_argument("camera: decimation step must be >= 1");
  CameraIntrinsics k = *this;
  // Pixel u' of the decimated image is pixel step*u' of the original.
  k.fx = fx / step;
  k.fy = fy / step;
  k.cx = cx / step;
  k.cy = cy / step;
  k.width = (width + step - 1) / step;
  k.height = (height + step - 1) / step;
  return k;
}

CameraIntrinsics CameraIntrinsics::kinect() {
  return CameraIntrinsics{};
}

PinholeCamera::PinholeCamera(const CameraIntrinsics& intrinsics) : k_(intrinsics) {
  k_.validate();
}

Eigen::Vector3f PinholeCamera::back_project(double u, double v, double z) const {
  return Eigen::Vector3f(static_cast<float>((u - k_.cx) * z / k_.fx),
                         static_cast<float>((v - k_.cy) * z / k_.fy), static_cast<float>(z));
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& p) const {
  return {k_.fx * p.x() / p.z() + k_.cx, k_.fy * p.y() / p.z() + k_.cy};
}

Eigen::Vector3d PinholeCamera::ray_direction(double u, double v) const {
  return Eigen::Vector3d((u - k_.cx) / k_.fx, (v - k_.cy) / k_.fy, 1.0).normalized();
}

PointCloud PinholeCamera::to_points(const DepthImage& image) const {
  if (image.width != k_.width || image.height != k_.height) {
    throw std::invalid_argument("camera: depth image is " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " but the camera is " +
                                std::to_string(k_.width) + "x" + std::to_string(k_.height));
  }
  PointCloud out;
  out.reserve(image.depth_m.size());
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const float z = image.at(u, v);
      if (std::isfinite(z) && z > 0.0f && in_range(z)) out.push_back(back_project(u, v, z));
    }
  }
  return out;
}

OrganisedCloud PinholeCamera::to_organised_cloud(const DepthImage& image) const {
  if (image.width != k_.width || image.height != k_.height) {
    throw std::invalid_argument("camera: depth image size differs from the camera's");
  }
  OrganisedCloud out{image.width, image.height, {}};
  out.points.resize(image.depth_m.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const float z = image.at(u, v);
      const std::size_t i = static_cast<std::size_t>(v) * image.width + u;
      out.points[i] = (std::isfinite(z) && z > 0.0f && in_range(z)) ? back_project(u, v, z)
                                                                    : Eigen::Vector3f(nan, nan, nan);
    }
  }
  return out;
}

}  // namespace speleo::sensors
