#pragma once
/// @file primitives.hpp
/// @brief Triangle meshes of SDF primitive shapes, centred at the origin (normals outward).

#include <Eigen/Core>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim {

/// Box of the given full extents (12 triangles).
[[nodiscard]] TriangleMesh make_box(const Eigen::Vector3d& size);
/// Square patch of the plane through the origin with @p normal, @p size along its two in-plane axes
/// (2 triangles, facing the normal). SDF's in-plane axes for normal +z are x and y.
[[nodiscard]] TriangleMesh make_plane(const Eigen::Vector3d& normal, const Eigen::Vector2d& size);
/// UV sphere (@p segments around, segments/2 rings).
[[nodiscard]] TriangleMesh make_sphere(double radius, int segments = 24);
/// Closed cylinder along z, @p length long.
[[nodiscard]] TriangleMesh make_cylinder(double radius, double length, int segments = 24);

}  // namespace speleo::sim
