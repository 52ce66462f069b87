#include "speleo/sim/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "speleo/sim/depth_camera.hpp"

namespace speleo::sim {
namespace {
std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& s) {
  return static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53;
}
}  // namespace

SurfaceSamples sample_surface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed) {
  if (count == 0) throw std::invalid_argument("surface samples: count must be > 0");
  std::vector<double> cumulative(mesh.triangle_count());
  double total = 0.0;
  for (std::size_t i = 0; i < mesh.triangle_count(); ++i) cumulative[i] = (total += mesh.triangle_area(i));
  if (!(total > 0.0)) throw std::invalid_argument("surface samples: the mesh has no area");
  SurfaceSamples out;
  out.total_area_m2 = total;
  out.points.reserve(count);
  out.triangles.reserve(count);
  std::uint64_t s = seed * 0x9E3779B97F4A7C15ull + 7;
  for (std::size_t n = 0; n < count; ++n) {
    const double pick = uniform(s) * total;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const std::size_t t =
        std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), cumulative.size() - 1);
    const double r1 = std::sqrt(uniform(s)), r2 = uniform(s);
    const Eigen::Vector3d p =
        (1.0 - r1) * mesh.corner(t, 0) + r1 * (1.0 - r2) * mesh.corner(t, 1) + r1 * r2 * mesh.corner(t, 2);
    out.points.push_back(p);
    out.triangles.push_back(static_cast<std::uint32_t>(t));
  }
  return out;
}

CoverageTracker::CoverageTracker(const RayScene& scene, SurfaceSamples samples,
                                 const sensors::CameraIntrinsics& camera)
    : scene_(&scene), samples_(std::move(samples)), k_(camera) {
  k_.validate();
  seen_.assign(samples_.points.size(), false);
}

std::size_t CoverageTracker::add_view(const geometry::Pose& body_in_world) {
  const geometry::Pose optical = DepthCamera::optical_pose(body_in_world);
  const Eigen::Matrix3d rt = optical.rotation().transpose();
  const Eigen::Vector3d o = optical.translation();
  // Farthest point of the frustum: a corner at depth max_range.
  const double ax = std::max(k_.cx + 0.5, k_.width - 0.5 - k_.cx) / k_.fx;
  const double ay = std::max(k_.cy + 0.5, k_.height - 0.5 - k_.cy) / k_.fy;
  const double max2 = k_.max_range * k_.max_range * (1.0 + ax * ax + ay * ay) * 1.0001;
  std::size_t fresh = 0;
  for (std::size_t i = 0; i < samples_.points.size(); ++i) {
    if (seen_[i]) continue;
    const Eigen::Vector3d d = samples_.points[i] - o;
    if (d.squaredNorm() > max2) continue;
    const Eigen::Vector3d q = rt * d;
    if (q.z() < k_.min_range || q.z() > k_.max_range) continue;
    const double u = k_.fx * q.x() / q.z() + k_.cx, v = k_.fy * q.y() / q.z() + k_.cy;
    if (u < -0.5 || v < -0.5 || u >= k_.width - 0.5 || v >= k_.height - 0.5) continue;
    const double dist = d.norm();
    if (dist > 0.02 && scene_->occluded(o, d / dist, 0.0, dist - 0.01)) continue;
    seen_[i] = true;
    ++fresh;
  }
  seen_count_ += fresh;
  return fresh;
}

double CoverageTracker::coverage() const {
  return samples_.points.empty()
             ? 0.0
             : static_cast<double>(seen_count_) / static_cast<double>(samples_.points.size());
}

}  // namespace speleo::sim
