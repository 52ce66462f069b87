// for_each_segment_voxel (observed_voxels.hpp): Amanatides–Woo traversal of a segment clipped to a box.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace speleo::explore {

template <class Visit>
void for_each_segment_voxel(const CoverageLattice& lattice, const Eigen::Vector3d& origin,
                            const Eigen::Vector3d& end, Visit&& visit) {
  if (!origin.allFinite() || !end.allFinite()) return;
  const double res = lattice.resolution_m;
  // Work in voxel units: the grid spans [0, size) per axis.
  const Eigen::Vector3d a = (origin - lattice.origin) / res;
  const Eigen::Vector3d b = (end - lattice.origin) / res;
  const Eigen::Vector3d d = b - a;
  double t0 = 0.0, t1 = 1.0;  // clip the segment a + t d, t in [0, 1], to the box (slabs)
  for (int i = 0; i < 3; ++i) {
    const double hi = lattice.size[i];
    if (d[i] == 0.0) {
      if (a[i] < 0.0 || a[i] >= hi) return;
      continue;
    }
    double u = (0.0 - a[i]) / d[i], v = (hi - a[i]) / d[i];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
  }
  if (t0 > t1) return;
  const Eigen::Vector3d p = a + t0 * d;
  Eigen::Vector3i cell, step;
  Eigen::Vector3d t_max, t_delta;
  for (int i = 0; i < 3; ++i) {
    cell[i] = std::clamp(static_cast<int>(std::floor(p[i])), 0, lattice.size[i] - 1);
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
    visit(lattice.index(cell.x(), cell.y(), cell.z()));
    int axis = 0;
    if (t_max[1] < t_max[axis]) axis = 1;
    if (t_max[2] < t_max[axis]) axis = 2;
    if (t_max[axis] > t1) break;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= lattice.size[axis]) break;
    t_max[axis] += t_delta[axis];
  }
}

}  // namespace speleo::explore
