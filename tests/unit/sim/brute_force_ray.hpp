#pragma once
/// @file brute_force_ray.hpp
/// @brief The sim tests' independent ray-casting oracle: every triangle, double precision, no Embree.

#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "speleo/sim/triangle_mesh.hpp"

namespace speleo::sim::oracle {

/// Independent oracle: nearest ray parameter over every triangle (Möller–Trumbore in double).
inline std::optional<double> brute_force(const TriangleMesh& mesh, const Eigen::Vector3d& o,
                                         const Eigen::Vector3d& d) {
  std::optional<double> best;
  for (std::size_t i = 0; i < mesh.triangle_count(); ++i) {
    const Eigen::Vector3d a = mesh.corner(i, 0), e1 = mesh.corner(i, 1) - a, e2 = mesh.corner(i, 2) - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) / det;
    if (t > 0.0 && (!best || t < *best)) best = t;
  }
  return best;
}

}  // namespace speleo::sim::oracle
