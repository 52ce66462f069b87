#include "speleo/sim/triangle_mesh.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::sim {
namespace {
constexpr std::size_t kMaxVertices = 0xFFFFFFFFu;
}  // namespace

Aabb TriangleMesh::bounds() const {
  Aabb box;
  for (const Triangle& t : triangles) {
    for (std::uint32_t i : t) box.extend(vertices[i].cast<double>());
  }
  return box;
}

double TriangleMesh::triangle_area(std::size_t i) const {
  const Eigen::Vector3d a = corner(i, 0);
  return 0.5 * (corner(i, 1) - a).cross(corner(i, 2) - a).norm();
}

double TriangleMesh::surface_area() const {
  double sum = 0.0;
  for (std::size_t i = 0; i < triangles.size(); ++i) sum += triangle_area(i);
  return sum;
}

Eigen::Vector3d TriangleMesh::triangle_normal(std::size_t i) const {
  const Eigen::Vector3d a = corner(i, 0);
  const Eigen::Vector3d n = (corner(i, 1) - a).cross(corner(i, 2) - a);
  const double len = n.norm();
  return len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

std::uint32_t TriangleMesh::add_vertex(const Eigen::Vector3d& p) {
  if (vertices.size() >= kMaxVertices) throw std::length_error("mesh: more than 2^32 - 1 vertices");
  vertices.push_back(p.cast<float>());
  return static_cast<std::uint32_t>(vertices.size() - 1);
}

void TriangleMesh::add_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c) {
  const std::uint32_t ia = add_vertex(a);
  const std::uint32_t ib = add_vertex(b);
  const std::uint32_t ic = add_vertex(c);
  triangles.push_back({ia, ib, ic});
}

void TriangleMesh::transform(const geometry::Pose& pose, const Eigen::Vector3d& scale) {
  const Eigen::Matrix3d m = pose.rotation() * scale.asDiagonal();
  const Eigen::Vector3d& t = pose.translation();
  for (Eigen::Vector3f& v : vertices) v = (m * v.cast<double>() + t).cast<float>();
  // A mirroring scale (odd number of negative factors) flips the winding; keep normals outward.
  if (scale.prod() < 0.0) {
    for (Triangle& tri : triangles) std::swap(tri[1], tri[2]);
  }
}

TriangleMesh TriangleMesh::transformed(const geometry::Pose& pose, const Eigen::Vector3d& scale) const {
  TriangleMesh out = *this;
  out.transform(pose, scale);
  return out;
}

void TriangleMesh::append(const TriangleMesh& other) {
  if (vertices.size() + other.vertices.size() > kMaxVertices) {
    throw std::length_error("mesh: more than 2^32 - 1 vertices");
  }
  const auto offset = static_cast<std::uint32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const Triangle& t : other.triangles)
    triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

void TriangleMesh::validate() const {
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite())
      throw std::invalid_argument("mesh: vertex " + std::to_string(i) + " is not finite");
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (std::uint32_t idx : triangles[i]) {
      if (idx >= vertices.size()) {
        throw std::invalid_argument("mesh: triangle " + std::to_string(i) + " refers to vertex " +
                                    std::to_string(idx) + " of " + std::to_string(vertices.size()));
      }
    }
  }
}

}  // namespace speleo::sim
