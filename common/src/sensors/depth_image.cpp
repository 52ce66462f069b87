#include "speleo/sensors/depth_image.hpp"

#include <cmath>
#include <stdexcept>

namespace speleo::sensors {

std::size_t DepthImage::valid_count() const {
  std::size_t n = 0;
  for (float d : depth_m) n += (std::isfinite(d) && d > 0.0f) ? 1 : 0;
  return n;
}

PointCloud OrganisedCloud::valid_points() const {
  PointCloud out;
  out.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) out.push_back(p);
  }
  return out;
}

namespace {
template <typename T>
std::vector<T> decimate_grid(const std::vector<T>& in, int width, int height, int step, int& out_w,
                             int& out_h) {
  if (step < 1) throw std::invalid_argument("decimate: step must be >= 1");
  out_w = (width + step - 1) / step;
  out_h = (height + step - 1) / step;
  std::vector<T> out;
  out.reserve(static_cast<std::size_t>(out_w) * out_h);
  for (int v = 0; v < height; v += step) {
    for (int u = 0; u < width; u += step) out.push_back(in[static_cast<std::size_t>(v) * width + u]);
  }
  return out;
}
}  // namespace

DepthImage decimate(const DepthImage& image, int step) {
  DepthImage out;
  out.depth_m = decimate_grid(image.depth_m, image.width, image.height, step, out.width, out.height);
  return out;
}

OrganisedCloud decimate(const OrganisedCloud& cloud, int step) {
  if (!cloud.organised()) throw std::invalid_argument("decimate: cloud is not organised");
  OrganisedCloud out;
  out.points = decimate_grid(cloud.points, cloud.width, cloud.height, step, out.width, out.height);
  return out;
}

}  // namespace speleo::sensors
