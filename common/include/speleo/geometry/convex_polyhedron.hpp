#pragma once
/// @file convex_polyhedron.hpp
/// @brief Convex polyhedra with exact clipping, intersection and volume.
///
/// A polyhedron is stored as a boundary representation: a vertex list and faces given as vertex loops,
/// counter-clockwise when seen from outside, each with its outward supporting plane. Every face plane is
/// also a half-space of the polyhedron, so the same object is its own H-representation.
///
/// Tolerances: classifying a vertex against a cutting plane uses eps = tolerance * d, where d is the
/// diagonal of the polyhedron's axis-aligned bounding box (scale-free, default tolerance 1e-9). Vertices
/// within eps of the plane count as lying on it; cap vertices closer than eps merge. A clip that leaves no
/// vertex strictly inside (more than eps) gives the empty polyhedron, so results thinner than eps (a shared
/// face, edge or vertex) are empty with volume 0 rather than slivers of rounding noise.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"

namespace speleo::geometry {

/// @brief An oriented plane n . x = offset with unit normal n; the inside half-space is n . x <= offset.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit length, pointing out of the kept side
  double offset = 0.0;

  /// @brief The plane through @p point with outward @p normal (any non-zero length).
  /// @throws std::invalid_argument when the normal is zero or anything is not finite.
  [[nodiscard]] static Plane from_point_normal(const Eigen::Vector3d& point, const Eigen::Vector3d& normal);
  /// @brief Signed distance, positive outside (the side the normal points to).
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& x) const { return normal.dot(x) - offset; }
  /// @brief The same plane keeping the other side.
  [[nodiscard]] Plane flipped() const { return Plane{-normal, -offset}; }
};

/// @brief One face: a vertex loop (indices, counter-clockwise seen from outside) and its outward plane.
struct PolyhedronFace {
  std::vector<int> loop;
  Plane plane;
};

/// @brief A bounded convex polyhedron, possibly empty.
class ConvexPolyhedron {
 public:
  static constexpr double kDefaultTolerance = 1e-9;  ///< relative to the bounding-box diagonal

  ConvexPolyhedron() = default;  ///< the empty polyhedron

  /// @brief The intersection of the half-spaces n . x <= offset (normals need not be unit length).
  ///
  /// Built by clipping the cube [-bound, bound]^3 by every plane; the result is empty when the half-spaces
  /// do not meet. @throws std::invalid_argument on a zero or non-finite plane, or when the intersection is
  /// unbounded (reaches the bounding cube).
  [[nodiscard]] static ConvexPolyhedron from_half_spaces(const std::vector<Plane>& planes,
                                                         double bound = 1e6);
  /// @brief A pyramid over a planar convex polygon @p base (>= 3 vertices in loop order, either direction).
  /// @throws std::invalid_argument when the base is degenerate, non-planar or non-convex, or the apex lies
  /// in the base plane.
  [[nodiscard]] static ConvexPolyhedron pyramid(const Eigen::Vector3d& apex,
                                                const std::vector<Eigen::Vector3d>& base);
  /// @brief The axis-aligned box [lo, hi]. @throws std::invalid_argument unless lo < hi componentwise.
  [[nodiscard]] static ConvexPolyhedron box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

  /// @brief The part on the inside of @p plane (n . x <= offset); the cut is closed by a cap face.
  /// @throws std::invalid_argument when the plane is zero or not finite.
  [[nodiscard]] ConvexPolyhedron clipped(const Plane& plane, double tolerance = kDefaultTolerance) const;
  /// @brief The intersection with @p other: this clipped by every face plane of @p other.
  [[nodiscard]] ConvexPolyhedron intersection(const ConvexPolyhedron& other,
                                              double tolerance = kDefaultTolerance) const;
  /// @brief The image under @p pose (x -> R x + t).
  [[nodiscard]] ConvexPolyhedron transformed(const Pose& pose) const;

  /// @brief Exact volume (sum of tetrahedra from the vertex centroid over fan-triangulated faces); 0 if
  /// empty.
  [[nodiscard]] double volume() const;
  /// @brief Whether every face plane has signed distance <= @p tolerance (absolute) at @p x.
  [[nodiscard]] bool contains(const Eigen::Vector3d& x, double tolerance = 0.0) const;

  [[nodiscard]] bool empty() const { return faces_.empty(); }
  [[nodiscard]] const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  [[nodiscard]] const std::vector<PolyhedronFace>& faces() const { return faces_; }
  /// @brief Number of distinct edges (each shared by two faces in a closed surface).
  [[nodiscard]] std::size_t edge_count() const;
  /// @brief Lower and upper corners of the axis-aligned bounding box (zeros when empty).
  [[nodiscard]] Eigen::Vector3d bounds_min() const;
  [[nodiscard]] Eigen::Vector3d bounds_max() const;

 private:
  ConvexPolyhedron(std::vector<Eigen::Vector3d> vertices, std::vector<PolyhedronFace> faces);
  [[nodiscard]] double scale() const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<PolyhedronFace> faces_;
};

/// @brief The intersection of two convex polyhedra (same as a.intersection(b)).
[[nodiscard]] ConvexPolyhedron intersect(const ConvexPolyhedron& a, const ConvexPolyhedron& b,
                                         double tolerance = ConvexPolyhedron::kDefaultTolerance);

}  // namespace speleo::geometry
