#pragma once
/// @file triangle_mesh.hpp
/// @brief An indexed triangle mesh (float vertices, uint32 triangles) and an axis-aligned box.

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"

namespace speleo::sim {

/// @brief Axis-aligned bounding box; empty until a point is added.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

  [[nodiscard]] bool empty() const { return !(min.array() <= max.array()).all(); }
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Aabb& other) {
    if (other.empty()) return;
    extend(other.min);
    extend(other.max);
  }
  /// Extent along each axis (zero when empty).
  [[nodiscard]] Eigen::Vector3d size() const {
    return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min);
  }
  [[nodiscard]] Eigen::Vector3d center() const { return 0.5 * (min + max); }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
};

/// Three vertex indices, counter-clockwise seen from the side the normal points to.
using Triangle = std::array<std::uint32_t, 3>;

/// @brief Indexed triangle mesh in metres.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;

  [[nodiscard]] std::size_t vertex_count() const { return vertices.size(); }
  [[nodiscard]] std::size_t triangle_count() const { return triangles.size(); }
  [[nodiscard]] bool empty() const { return triangles.empty(); }

  /// Box over the vertices that triangles use (unused vertices do not count).
  [[nodiscard]] Aabb bounds() const;
  /// Sum of triangle areas, m^2.
  [[nodiscard]] double surface_area() const;
  [[nodiscard]] double triangle_area(std::size_t i) const;
  /// Unit geometric normal of triangle @p i (right-hand rule over its indices; zero if degenerate).
  [[nodiscard]] Eigen::Vector3d triangle_normal(std::size_t i) const;
  /// Corner @p corner (0..2) of triangle @p i.
  [[nodiscard]] Eigen::Vector3d corner(std::size_t i, int corner) const {
    return vertices[triangles[i][static_cast<std::size_t>(corner)]].cast<double>();
  }

  /// Adds a vertex, returning its index. @throws std::length_error past 2^32 - 1 vertices.
  std::uint32_t add_vertex(const Eigen::Vector3d& p);
  /// Adds a triangle over three new vertices.
  void add_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

  /// In place: x <- pose.rotation * (scale ∘ x) + pose.translation (scale per axis, applied first).
  void transform(const geometry::Pose& pose, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());
  /// A transformed copy (see transform()).
  [[nodiscard]] TriangleMesh transformed(const geometry::Pose& pose,
                                         const Eigen::Vector3d& scale = Eigen::Vector3d::Ones()) const;
  /// Appends @p other's triangles (indices shifted). @throws std::length_error past 2^32 - 1 vertices.
  void append(const TriangleMesh& other);

  /// @throws std::invalid_argument when an index is out of range or a vertex is not finite.
  void validate() const;
};

}  // namespace speleo::sim
