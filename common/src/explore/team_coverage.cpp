#include "speleo/explore/team_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace speleo::explore {

TeamCoverage::TeamCoverage(sim::VoxelGrid truth) : truth_(std::move(truth)), seen_(truth_.cells.size(), 0) {
  if (truth_.cells.empty() || !(truth_.resolution_m > 0.0)) {
    throw std::invalid_argument("coverage: empty ground-truth grid");
  }
  for (sim::VoxelState s : truth_.cells) targets_ += s != sim::VoxelState::outside ? 1 : 0;
  if (targets_ == 0) throw std::invalid_argument("coverage: the ground truth has no free or occupied voxel");
}

void TeamCoverage::mark(std::size_t index) {
  if (seen_[index] != 0) return;
  seen_[index] = 1;
  if (truth_.cells[index] != sim::VoxelState::outside) {
    ++observed_;
    ++fresh_;
  }
}

std::size_t TeamCoverage::add_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& end) {
  fresh_ = 0;
  if (!origin.allFinite() || !end.allFinite()) return 0;
  const double res = truth_.resolution_m;
  // Work in voxel units: the grid spans [0, size) per axis.
  const Eigen::Vector3d a = (origin - truth_.origin) / res;
  const Eigen::Vector3d b = (end - truth_.origin) / res;
  const Eigen::Vector3d d = b - a;
  double t0 = 0.0, t1 = 1.0;  // clip the segment a + t d, t in [0, 1], to the box (slabs)
  for (int i = 0; i < 3; ++i) {
    const double hi = truth_.size[i];
    if (d[i] == 0.0) {
      if (a[i] < 0.0 || a[i] >= hi) return 0;
      continue;
    }
    double u = (0.0 - a[i]) / d[i], v = (hi - a[i]) / d[i];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
  }
  if (t0 > t1) return 0;
  const Eigen::Vector3d p = a + t0 * d;
  Eigen::Vector3i cell, step;
  Eigen::Vector3d t_max, t_delta;
  for (int i = 0; i < 3; ++i) {
    cell[i] = std::clamp(static_cast<int>(std::floor(p[i])), 0, truth_.size[i] - 1);
    if (d[i] > 0.0) {
      step[i] = 1;
      t_delta[i] = 1.0 / d[i];
      t_max[i] = (cell[i] + 1 - a[i]) / d[i];
    } else if (d[i] < 0.0) {
      step[i] = -1;
      t_delta[i] = -1.0 / d[i];
      t_max[i] = (cell[i] - a[i]) / d[i];
    } else {
      step[i] = 0;
      t_delta[i] = t_max[i] = std::numeric_limits<double>::infinity();
    }
  }
  for (;;) {
    mark(truth_.index(cell.x(), cell.y(), cell.z()));
    int axis = 0;
    if (t_max[1] < t_max[axis]) axis = 1;
    if (t_max[2] < t_max[axis]) axis = 2;
    if (t_max[axis] > t1) break;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= truth_.size[axis]) break;
    t_max[axis] += t_delta[axis];
  }
  return fresh_;
}

std::size_t TeamCoverage::add_scan(const Eigen::Vector3d& origin, std::span<const Eigen::Vector3f> points) {
  std::size_t fresh = 0;
  for (const Eigen::Vector3f& q : points) fresh += add_ray(origin, q.cast<double>());
  return fresh;
}

}  // namespace speleo::explore
