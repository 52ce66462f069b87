#include "speleo/sim/primitives.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace speleo::sim {

TriangleMesh make_box(const Eigen::Vector3d& size) {
  TriangleMesh m;
  const Eigen::Vector3d h = 0.5 * size.cwiseAbs();
  for (int i = 0; i < 8; ++i) {
    m.add_vertex(
        Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()));
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

TriangleMesh make_plane(const Eigen::Vector3d& normal, const Eigen::Vector2d& size) {
  const Eigen::Quaterniond q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal.normalized());
  const Eigen::Vector3d ax = q * Eigen::Vector3d::UnitX() * (0.5 * size.x());
  const Eigen::Vector3d ay = q * Eigen::Vector3d::UnitY() * (0.5 * size.y());
  TriangleMesh m;
  m.add_vertex(-ax - ay);
  m.add_vertex(ax - ay);
  m.add_vertex(ax + ay);
  m.add_vertex(-ax + ay);
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TriangleMesh make_sphere(double radius, int segments) {
  TriangleMesh m;
  const int rings = std::max(2, segments / 2);
  segments = std::max(3, segments);
  for (int r = 0; r <= rings; ++r) {
    const double theta = std::numbers::pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / segments;
      m.add_vertex(radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                            std::cos(theta)));
    }
  }
  auto idx = [&](int r, int s) { return static_cast<std::uint32_t>(r * segments + (s % segments)); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      if (r > 0) m.triangles.push_back({idx(r, s), idx(r + 1, s), idx(r, s + 1)});
      if (r < rings - 1) m.triangles.push_back({idx(r, s + 1), idx(r + 1, s), idx(r + 1, s + 1)});
    }
  }
  return m;
}

TriangleMesh make_cylinder(double radius, double length, int segments) {
  TriangleMesh m;
  segments = std::max(3, segments);
  const double h = 0.5 * length;
  for (int s = 0; s < segments; ++s) {
    const double phi = 2.0 * std::numbers::pi * s / segments;
    m.add_vertex(Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), -h));
    m.add_vertex(Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), h));
  }
  const std::uint32_t bottom = m.add_vertex(Eigen::Vector3d(0, 0, -h));
  const std::uint32_t top = m.add_vertex(Eigen::Vector3d(0, 0, h));
  for (int s = 0; s < segments; ++s) {
    const auto b0 = static_cast<std::uint32_t>(2 * s), t0 = b0 + 1;
    const auto b1 = static_cast<std::uint32_t>(2 * ((s + 1) % segments)), t1 = b1 + 1;
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
    m.triangles.push_back({bottom, b1, b0});
    m.triangles.push_back({top, t0, t1});
  }
  return m;
}

}  // namespace speleo::sim
