#pragma once
/// @file ray_traversal.hpp
/// @brief The voxel lattice and the exact voxel traversal of a segment (Amanatides & Woo's 3-D DDA).
///
/// The traversal reproduces octomap::OcTreeBaseImpl::computeRayKeys operation for operation (float
/// direction, double tMax/tDelta, the same tie-breaking and the same stopping rules), so that a lattice
/// anchored at 0 and an OcTree of the same resolution visit the same voxels on the same rays.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace speleo::occupancy {

/// Integer voxel coordinates on a lattice (unbounded; grids address a window of it).
using VoxelKey = Eigen::Matrix<std::int32_t, 3, 1>;

/// Largest |key| a lattice hands out; coordinates beyond it are rejected by the grid's ray insertion.
inline constexpr double kMaxLatticeKey = 1 << 30;

/// @brief Voxel boundaries at anchor + k * resolution along each axis (k integer).
///
/// With anchor (0, 0, 0), key(p) = floor(p / resolution) is OctoMap's key minus its 2^15 offset,
/// computed with the same double arithmetic.
class Lattice {
 public:
  Lattice() = default;
  /// @throws std::invalid_argument when @p resolution is not finite and positive or the anchor not finite.
  explicit Lattice(double resolution, const Eigen::Vector3d& anchor = Eigen::Vector3d::Zero());

  [[nodiscard]] double resolution() const { return resolution_; }
  [[nodiscard]] double inverse_resolution() const { return inverse_resolution_; }
  [[nodiscard]] const Eigen::Vector3d& anchor() const { return anchor_; }

  /// floor((c - anchor) / resolution) along @p axis, as OctoMap's coordToKey computes it.
  [[nodiscard]] std::int32_t key(double c, int axis) const {
    return static_cast<std::int32_t>(std::floor(inverse_resolution_ * (c - anchor_[axis])));
  }
  /// Unclamped key value in double (to check a coordinate lies within +-kMaxLatticeKey first).
  [[nodiscard]] double key_value(double c, int axis) const {
    return std::floor(inverse_resolution_ * (c - anchor_[axis]));
  }
  [[nodiscard]] VoxelKey key(const Eigen::Vector3f& p) const {
    return {key(p.x(), 0), key(p.y(), 1), key(p.z(), 2)};
  }
  [[nodiscard]] VoxelKey key(const Eigen::Vector3d& p) const {
    return {key(p.x(), 0), key(p.y(), 1), key(p.z(), 2)};
  }
  /// Centre of voxel @p k along @p axis, as OctoMap's keyToCoord computes it.
  [[nodiscard]] double centre(std::int32_t k, int axis) const {
    return (static_cast<double>(k) + 0.5) * resolution_ + anchor_[axis];
  }
  [[nodiscard]] Eigen::Vector3d centre(const VoxelKey& k) const {
    return {centre(k.x(), 0), centre(k.y(), 1), centre(k.z(), 2)};
  }
  /// Lower corner of voxel @p k.
  [[nodiscard]] Eigen::Vector3d corner(const VoxelKey& k) const {
    return Eigen::Vector3d(k.x(), k.y(), k.z()) * resolution_ + anchor_;
  }

 private:
  double resolution_ = 0.1;
  double inverse_resolution_ = 10.0;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();
};

/// Where a traversal may start and stop, in metres along the (unit) ray direction.
struct TraversalWindow {
  /// Skip to just before this distance (0: start at the origin's voxel). The state is advanced by
  /// multiplication, so voxels past the skip may differ from an unskipped walk in rounding ties only.
  double skip_to = 0.0;
  /// Stop once the next voxel is entered beyond this distance.
  double stop_after = std::numeric_limits<double>::infinity();
};

namespace detail {

/// The traversal's state: the current voxel's key, the distances at which the ray leaves it along each axis
/// (t_max) and the spacing of crossings (t_delta), as computeRayKeys holds them.
struct RayState {
  std::int32_t key[3];
  std::int32_t end_key[3];
  int step[3];
  double t_max[3];
  double t_delta[3];
  float length;
};

/// Initialises @p s for the ray (OctoMap's initialisation phase, skip applied); false when there is nothing
/// to visit (both ends in one voxel, or the skip passed the end).
inline bool setup_ray(const Lattice& lattice, const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
                      const TraversalWindow& window, RayState& s) {
  for (int i = 0; i < 3; ++i) {
    s.key[i] = lattice.key(origin[i], i);
    s.end_key[i] = lattice.key(end[i], i);
  }
  if (s.key[0] == s.end_key[0] && s.key[1] == s.end_key[1] && s.key[2] == s.end_key[2]) return false;

  // OctoMap: point3d direction = end - origin; float length = (float) norm(); direction /= length.
  float direction[3] = {end.x() - origin.x(), end.y() - origin.y(), end.z() - origin.z()};
  const float norm_sq =
      direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2];
  s.length = static_cast<float>(std::sqrt(static_cast<double>(norm_sq)));
  for (float& d : direction) d /= s.length;

  const double resolution = lattice.resolution();
  for (int i = 0; i < 3; ++i) {
    s.step[i] = direction[i] > 0.0f ? 1 : (direction[i] < 0.0f ? -1 : 0);
    if (s.step[i] != 0) {
      double border = lattice.centre(s.key[i], i);
      border += static_cast<float>(s.step[i] * resolution * 0.5);
      s.t_max[i] = (border - static_cast<double>(origin[i])) / static_cast<double>(direction[i]);
      s.t_delta[i] = resolution / std::fabs(direction[i]);
    } else {
      s.t_max[i] = std::numeric_limits<double>::max();
      s.t_delta[i] = std::numeric_limits<double>::max();
    }
  }

  if (window.skip_to > 0.0) {
    for (int i = 0; i < 3; ++i) {
      if (s.step[i] == 0 || !(s.t_max[i] < window.skip_to)) continue;
      const double crossings = std::floor((window.skip_to - s.t_max[i]) / s.t_delta[i]) + 1.0;
      s.key[i] += s.step[i] * static_cast<std::int32_t>(crossings);
      s.t_max[i] += crossings * s.t_delta[i];
    }
    if (s.key[0] == s.end_key[0] && s.key[1] == s.end_key[1] && s.key[2] == s.end_key[2]) return false;
    if (std::min(std::min(s.t_max[0], s.t_max[1]), s.t_max[2]) > s.length) return false;
  }
  return true;
}

}  // namespace detail

/// @brief Visits the voxels a segment passes through from @p origin's voxel up to, but excluding, @p end's
/// voxel (OctoMap's computeRayKeys: nothing when both lie in one voxel).
///
/// @p visit is called as visit(const std::int32_t key[3]) and returns false to stop the walk. The keys come
/// in order, each a face neighbour of the one before. Inputs must be finite with keys within
/// +-kMaxLatticeKey (the grid checks this).
template <class Visit>
inline void traverse_ray(const Lattice& lattice, const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
                         Visit&& visit, const TraversalWindow& window = {}) {
  detail::RayState s;
  if (!detail::setup_ray(lattice, origin, end, window, s)) return;
  std::int32_t* key = s.key;
  const std::int32_t* end_key = s.end_key;
  double* t_max = s.t_max;
  if (!visit(static_cast<const std::int32_t*>(key))) return;

  while (true) {
    int dim;
    if (t_max[0] < t_max[1]) {
      dim = t_max[0] < t_max[2] ? 0 : 2;
    } else {
      dim = t_max[1] < t_max[2] ? 1 : 2;
    }
    const double t_entry = t_max[dim];
    key[dim] += s.step[dim];
    t_max[dim] += s.t_delta[dim];
    if (key[0] == end_key[0] && key[1] == end_key[1] && key[2] == end_key[2]) return;
    // OctoMap: stop when rounding carried the walk past the end without meeting its voxel.
    const double t_exit = std::min(std::min(t_max[0], t_max[1]), t_max[2]);
    if (t_exit > s.length) return;
    if (t_entry > window.stop_after) return;
    if (!visit(static_cast<const std::int32_t*>(key))) return;
  }
}

}  // namespace speleo::occupancy
