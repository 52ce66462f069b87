#include "speleo/sensors/frustum.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

namespace speleo::sensors {

namespace {

struct Ball {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = std::numeric_limits<double>::infinity();
};

/// Circumscribed ball of 2, 3 or 4 points (smallest sphere through all of them); nullopt if degenerate.
std::optional<Ball> circumball(const std::vector<Eigen::Vector3d>& p) {
  const Eigen::Vector3d& a = p[0];
  if (p.size() == 2) return Ball{(a + p[1]) / 2.0, (p[1] - a).norm() / 2.0};
  const Eigen::Vector3d ab = p[1] - a, ac = p[2] - a;
  const Eigen::Vector3d n = ab.cross(ac);
  if (n.squaredNorm() < 1e-24 * ab.squaredNorm() * ac.squaredNorm()) return std::nullopt;
  if (p.size() == 3) {
    const Eigen::Vector3d off =
        (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2.0 * n.squaredNorm());
    return Ball{a + off, off.norm()};
  }
  Eigen::Matrix3d m;
  m.row(0) = ab.transpose(), m.row(1) = ac.transpose(), m.row(2) = (p[3] - a).transpose();
  const double det = m.determinant();
  if (std::abs(det) < 1e-12 * ab.norm() * ac.norm() * (p[3] - a).norm()) return std::nullopt;
  const Eigen::Vector3d rhs(ab.squaredNorm() / 2.0, ac.squaredNorm() / 2.0, (p[3] - a).squaredNorm() / 2.0);
  const Eigen::Vector3d off = m.partialPivLu().solve(rhs);
  return Ball{a + off, off.norm()};
}

/// Exact smallest enclosing ball of five points: the smallest circumball of 2, 3 or 4 of them that holds all.
Ball smallest_enclosing_ball(const std::array<Eigen::Vector3d, 5>& points) {
  Ball best;
  for (unsigned mask = 3; mask < 32; ++mask) {
    const int count = std::popcount(mask);
    if (count < 2 || count > 4) continue;
    std::vector<Eigen::Vector3d> subset;
    for (std::size_t i = 0; i < 5; ++i) {
      if (mask & (1u << i)) subset.push_back(points[i]);
    }
    const std::optional<Ball> ball = circumball(subset);
    if (!ball || ball->radius >= best.radius) continue;
    const double slack = 1e-9 * ball->radius;
    if (std::all_of(points.begin(), points.end(), [&](const Eigen::Vector3d& x) {
          return (x - ball->centre).norm() <= ball->radius + slack;
        })) {
      best = *ball;
    }
  }
  best.radius *= 1.0 + 1e-9;  // covers the containment slack and rounding
  return best;
}

}  // namespace

Frustum::Frustum(const CameraIntrinsics& intrinsics, const geometry::Pose& map_from_optical)
    : k_(intrinsics), pose_(map_from_optical) {
  k_.validate();
  x_lo_ = (-0.5 - k_.cx) / k_.fx;
  x_hi_ = (k_.width - 0.5 - k_.cx) / k_.fx;
  y_lo_ = (-0.5 - k_.cy) / k_.fy;
  y_hi_ = (k_.height - 0.5 - k_.cy) / k_.fy;
  const double r = k_.max_range;
  const std::array<Eigen::Vector3d, 4> optical = {
      Eigen::Vector3d(x_lo_ * r, y_lo_ * r, r), Eigen::Vector3d(x_hi_ * r, y_lo_ * r, r),
      Eigen::Vector3d(x_hi_ * r, y_hi_ * r, r), Eigen::Vector3d(x_lo_ * r, y_hi_ * r, r)};
  for (std::size_t i = 0; i < 4; ++i) corners_[i] = pose_.apply(optical[i]);
  volume_ = (x_hi_ - x_lo_) * (y_hi_ - y_lo_) * r * r * r / 3.0;
  solid_ = geometry::ConvexPolyhedron::pyramid(
      apex(), std::vector<Eigen::Vector3d>(corners_.begin(), corners_.end()));

  std::array<Eigen::Vector3d, 5> points;
  points[0] = apex();
  std::copy(corners_.begin(), corners_.end(), points.begin() + 1);
  const Ball ball = smallest_enclosing_ball(points);
  sphere_centre_ = ball.centre;
  sphere_radius_ = ball.radius;
}

Eigen::Vector3d Frustum::point_from_unit_cube(const Eigen::Vector3d& s) const {
  const double depth = k_.max_range * std::cbrt(s.z());
  const Eigen::Vector3d p((x_lo_ + (x_hi_ - x_lo_) * s.x()) * depth,
                          (y_lo_ + (y_hi_ - y_lo_) * s.y()) * depth, depth);
  return pose_.apply(p);
}

bool bounding_spheres_apart(const Frustum& a, const Frustum& b) {
  return (a.bounding_centre() - b.bounding_centre()).norm() > a.bounding_radius() + b.bounding_radius();
}

double overlap_volume(const Frustum& a, const Frustum& b) {
  if (bounding_spheres_apart(a, b)) return 0.0;
  return a.polyhedron().intersection(b.polyhedron()).volume();
}

double overlap_fraction(const Frustum& a, const Frustum& b) {
  return std::clamp(overlap_volume(a, b) / a.volume(), 0.0, 1.0);
}

}  // namespace speleo::sensors
