/// @file ground_contact.cpp
/// @brief Ground-truth contacts of exploring robots with the cave and with each other.

#include "speleo/explore/ground_contact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace speleo::explore {
namespace {

/// The 26 unit directions towards a voxel's neighbours.
std::vector<Eigen::Vector3d> probe_directions() {
  std::vector<Eigen::Vector3d> out;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x)
        if (x || y || z) out.push_back(Eigen::Vector3d(x, y, z).normalized());
  return out;
}

}  // namespace

CaveContactCheck::CaveContactCheck(const sim::RayScene& scene, double body_radius_m)
    : scene_(scene), body_radius_m_(body_radius_m), probes_(probe_directions()) {
  if (!(body_radius_m > 0.0 && body_radius_m < kProbeRangeM))
    throw std::invalid_argument("explore: body_radius_m must be in (0, 2)");
}

CaveContact CaveContactCheck::check(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  CaveContact c;
  c.hit = (to - from).norm() > 0.0 && scene_.occluded(from, to - from, 0.0, 1.0);
  for (const Eigen::Vector3d& d : probes_) {
    const auto h = scene_.intersect(to, d, 0.0, kProbeRangeM);
    c.clearance_m = std::min(c.clearance_m, h ? h->t : kProbeRangeM);
  }
  c.hit = c.hit || c.clearance_m < body_radius_m_;
  return c;
}

PairContact pair_contact(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double body_radius_m,
                         double cylinder_radius_m, double cylinder_height_m) {
  const Eigen::Vector3d d = a - b;
  PairContact p;
  p.distance_m = d.norm();
  p.bodies_overlap = p.distance_m < 2 * body_radius_m;
  p.inside_cylinders = d.head<2>().norm() < 2 * cylinder_radius_m && std::abs(d.z()) < cylinder_height_m;
  return p;
}

ContactCounts count_contacts(const CaveContactCheck& cave,
                             const std::vector<std::vector<Eigen::Vector3d>>& paths,
                             const std::vector<double>& times, double body_radius_m, double cylinder_radius_m,
                             double cylinder_height_m) {
  ContactCounts c;
  const std::size_t n = paths.size();
  c.min_wall_clearance_m.assign(n, std::numeric_limits<double>::infinity());
  c.robot_cave_collisions.assign(n, 0);
  c.first_collision_time.assign(n, -1.0);
  c.first_collision_position.assign(n, Eigen::Vector3d::Zero());
  for (const auto& p : paths) {
    if (p.size() != times.size())
      throw std::invalid_argument("explore: a path's length differs from the times'");
  }
  for (std::size_t k = 0; k < times.size(); ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const CaveContact h = cave.check(paths[i][k == 0 ? 0 : k - 1], paths[i][k]);
      c.min_wall_clearance_m[i] = std::min(c.min_wall_clearance_m[i], h.clearance_m);
      if (!h.hit) continue;
      ++c.cave_collisions;
      ++c.robot_cave_collisions[i];
      if (c.first_collision_time[i] < 0.0) {
        c.first_collision_time[i] = times[k];
        c.first_collision_position[i] = paths[i][k];
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const PairContact p =
            pair_contact(paths[i][k], paths[j][k], body_radius_m, cylinder_radius_m, cylinder_height_m);
        c.min_robot_distance_m = std::min(c.min_robot_distance_m, p.distance_m);
        c.robot_collisions += p.bodies_overlap ? 1 : 0;
        c.cylinder_violations += p.inside_cylinders ? 1 : 0;
      }
    }
  }
  return c;
}

std::vector<Eigen::Vector3d> resample_path(const std::vector<PathPoint>& path,
                                           const std::vector<double>& times) {
  if (path.empty()) throw std::invalid_argument("explore: an empty path cannot be resampled");
  std::vector<Eigen::Vector3d> out;
  out.reserve(times.size());
  std::size_t k = 0;  // path[k].t <= t < path[k + 1].t once t is inside the path
  for (const double t : times) {
    while (k + 1 < path.size() && path[k + 1].t <= t) ++k;
    if (t <= path.front().t) {
      out.push_back(path.front().position);
    } else if (k + 1 >= path.size()) {
      out.push_back(path.back().position);
    } else {
      const PathPoint& a = path[k];
      const PathPoint& b = path[k + 1];
      const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
      out.push_back(a.position + w * (b.position - a.position));
    }
  }
  return out;
}

}  // namespace speleo::explore
