#pragma once
/// @file coverage.hpp
/// @brief Coverage for exploration: the fraction of a world's surface, by area, seen within sensor range.
///
/// The surface is represented by points sampled uniformly by area (triangle chosen with probability
/// proportional to its area, then a uniform point in it), so the fraction of points seen estimates the
/// fraction of area seen. A point counts as seen from a camera pose when it lies in the image (its
/// projection falls on the pixel grid), its depth along the optical axis is within
/// [min_range, max_range], and the segment from the camera to it is not blocked by the mesh (Embree
/// occlusion ray, ending 1 cm short of the point).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint32_t> triangles;  ///< the triangle each point lies on
  double total_area_m2 = 0.0;
};

/// @throws std::invalid_argument when the mesh has no area or @p count is 0.
[[nodiscard]] SurfaceSamples sample_surface(const TriangleMesh& mesh, std::size_t count,
                                            std::uint64_t seed = 1);

class CoverageTracker {
 public:
  /// @p scene must be built from the mesh the samples came from.
  CoverageTracker(const RayScene& scene, SurfaceSamples samples, const sensors::CameraIntrinsics& camera);

  /// Marks the points seen from the camera *body* pose (DepthCamera's convention); returns how many were
  /// seen for the first time.
  std::size_t add_view(const geometry::Pose& body_in_world);

  /// Seen fraction of the surface area, 0..1.
  [[nodiscard]] double coverage() const;
  [[nodiscard]] double seen_area_m2() const { return coverage() * samples_.total_area_m2; }
  [[nodiscard]] const std::vector<bool>& seen() const { return seen_; }
  [[nodiscard]] const SurfaceSamples& samples() const { return samples_; }

 private:
  const RayScene* scene_;
  SurfaceSamples samples_;
  sensors::CameraIntrinsics k_;
  std::vector<bool> seen_;
  std::size_t seen_count_ = 0;
};

}  // namespace speleo::sim
