#pragma once
/// @file ray_scene.hpp
/// @brief A triangle mesh prepared once for ray casting with Embree 3 (BVH built in the constructor).

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

/// @brief Sixteen rays in structure-of-arrays form, and their hits.
struct alignas(64) RayPacket16 {
  static constexpr int kSize = 16;
  // Input. Directions need not be unit length: t is measured in multiples of the direction.
  float ox[kSize], oy[kSize], oz[kSize];
  float dx[kSize], dy[kSize], dz[kSize];
  float tnear[kSize], tfar[kSize];
  int valid[kSize];  ///< -1 = cast this ray, 0 = ignore it
  // Output.
  float t[kSize];                         ///< hit parameter, +inf for no hit (or an ignored ray)
  float nx[kSize], ny[kSize], nz[kSize];  ///< geometric normal (not unit length, either side)
  std::uint32_t triangle[kSize];
};

/// @brief Ray casting over one mesh. Thread-safe for concurrent queries once built.
class RayScene {
 public:
  /// @throws std::invalid_argument when the mesh is empty or invalid; std::runtime_error when Embree fails.
  explicit RayScene(const TriangleMesh& mesh);
  ~RayScene();
  RayScene(RayScene&&) noexcept;
  RayScene& operator=(RayScene&&) noexcept;
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  struct Hit {
    double t = 0.0;                                    ///< in multiples of the direction's length
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit geometric normal, facing the ray
    std::uint32_t triangle = 0;
  };

  /// Nearest hit with t in [t_near, t_far], or nullopt.
  [[nodiscard]] std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                             double t_near = 0.0,
                                             double t_far = std::numeric_limits<double>::infinity()) const;
  /// Whether anything lies on the ray with t in [t_near, t_far].
  [[nodiscard]] bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                              double t_far) const;
  /// Casts the packet's valid rays (coherent rays, e.g. a 4x4 pixel tile, are fastest).
  void intersect(RayPacket16& packet) const;

  [[nodiscard]] const Aabb& bounds() const { return bounds_; }
  [[nodiscard]] std::size_t triangle_count() const { return triangle_count_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Aabb bounds_;
  std::size_t triangle_count_ = 0;
};

}  // namespace speleo::sim
