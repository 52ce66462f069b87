#include "speleo/sim/ground_truth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>

namespace speleo::sim {
namespace {

const std::array<Eigen::Vector3d, 26>& directions26() {
  static const std::array<Eigen::Vector3d, 26> dirs = [] {
    std::array<Eigen::Vector3d, 26> d;
    int n = 0;
    for (int x = -1; x <= 1; ++x)
      for (int y = -1; y <= 1; ++y)
        for (int z = -1; z <= 1; ++z) {
          if (x == 0 && y == 0 && z == 0) continue;
          d[static_cast<std::size_t>(n++)] = Eigen::Vector3d(x, y, z).normalized();
        }
    return d;
  }();
  return dirs;
}

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& s) {
  return static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53;
}

/// Nearest hit distance over the 26 directions (inf if one misses within range) and the hit count.
double nearest_wall(const RayScene& scene, const Eigen::Vector3d& p, double range, int& hits) {
  double nearest = std::numeric_limits<double>::infinity();
  hits = 0;
  for (const auto& d : directions26()) {
    if (auto h = scene.intersect(p, d, 0.0, range)) {
      ++hits;
      nearest = std::min(nearest, h->t);
    }
  }
  return nearest;
}

VoxelGrid empty_grid(const Aabb& box, double res, std::size_t max_voxels) {
  if (!(std::isfinite(res) && res > 0.0)) throw std::invalid_argument("voxels: resolution must be positive");
  if (box.empty()) throw std::invalid_argument("voxels: the mesh is empty");
  VoxelGrid g;
  g.resolution_m = res;
  g.origin = box.min - Eigen::Vector3d::Constant(res);
  const Eigen::Vector3d n = ((box.size() / res).array().ceil() + 2.0).matrix();
  const double total = n.x() * n.y() * n.z();
  if (total > static_cast<double>(max_voxels)) {
    throw std::invalid_argument("voxels: " + std::to_string(static_cast<long long>(total)) + " voxels at " +
                                std::to_string(res) + " m exceed the limit of " + std::to_string(max_voxels) +
                                "; use a coarser resolution");
  }
  g.size = n.cast<int>();
  g.cells.assign(static_cast<std::size_t>(total), VoxelState::outside);
  return g;
}

}  // namespace

std::optional<Eigen::Vector3i> VoxelGrid::voxel_of(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (p - origin) / resolution_m;
  const Eigen::Vector3i v = q.array().floor().cast<int>();
  if (!in_grid(v.x(), v.y(), v.z())) return std::nullopt;
  return v;
}

std::size_t VoxelGrid::count(VoxelState s) const {
  return static_cast<std::size_t>(std::count(cells.begin(), cells.end(), s));
}

double VoxelGrid::volume(VoxelState s) const {
  return static_cast<double>(count(s)) * resolution_m * resolution_m * resolution_m;
}

void GroundTruthOptions::validate() const {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0))
    throw std::invalid_argument("ground truth: resolution must be > 0");
  if (!(enclosure_fraction > 0.0 && enclosure_fraction <= 1.0)) {
    throw std::invalid_argument("ground truth: enclosure_fraction must be in (0, 1]");
  }
  if (!(enclosure_range_m > 0.0)) throw std::invalid_argument("ground truth: enclosure_range must be > 0");
}

bool triangle_box_overlap(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d centre = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const Eigen::Vector3d v0 = a - centre, v1 = b - centre, v2 = c - centre;
  // Box face normals.
  for (int i = 0; i < 3; ++i) {
    if (std::min({v0[i], v1[i], v2[i]}) > h[i] || std::max({v0[i], v1[i], v2[i]}) < -h[i]) return false;
  }
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
    const double r = h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  const Eigen::Vector3d e[3] = {v1 - v0, v2 - v1, v0 - v2};
  // Triangle plane.
  const Eigen::Vector3d n = e[0].cross(e[1]);
  if (n.squaredNorm() > 0.0 && separated(n)) return false;
  // Edge cross products.
  for (const auto& edge : e) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(i).cross(edge);
      if (axis.squaredNorm() > 1e-24 && separated(axis)) return false;
    }
  }
  return true;
}

namespace {

/// Calls @p visit(i, j, k) for every voxel of the lattice (voxel (i, j, k) spans origin + [i, i + 1) * res,
/// per axis) within [lo_key, hi_key] that triangle t overlaps.
template <class Visit>
void for_each_overlap(const TriangleMesh& mesh, std::size_t t, const Eigen::Vector3d& origin, double res,
                      const Eigen::Vector3i& lo_key, const Eigen::Vector3i& hi_key, Visit&& visit) {
  const Eigen::Vector3d a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
  const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
  // One voxel of slack each way: a triangle on a voxel boundary touches the closed boxes on both sides.
  const Eigen::Vector3i i0 = (((lo - origin) / res).array().floor().cast<int>() - 1).max(lo_key.array());
  const Eigen::Vector3i i1 = (((hi - origin) / res).array().floor().cast<int>() + 1).min(hi_key.array());
  for (int k = i0.z(); k <= i1.z(); ++k)
    for (int j = i0.y(); j <= i1.y(); ++j)
      for (int i = i0.x(); i <= i1.x(); ++i) {
        const Eigen::Vector3d vlo = origin + Eigen::Vector3d(i, j, k) * res;
        if (triangle_box_overlap(vlo, vlo + Eigen::Vector3d::Constant(res), a, b, c)) visit(i, j, k);
      }
}

}  // namespace

VoxelGrid occupied_voxels(const TriangleMesh& mesh, double resolution_m, std::size_t max_voxels) {
  VoxelGrid g = empty_grid(mesh.bounds(), resolution_m, max_voxels);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    for_each_overlap(mesh, t, g.origin, resolution_m, Eigen::Vector3i::Zero(),
                     g.size - Eigen::Vector3i::Ones(),
                     [&](int i, int j, int k) { g.cells[g.index(i, j, k)] = VoxelState::occupied; });
  }
  return g;
}

std::vector<Eigen::Vector3i> occupied_voxel_keys(const TriangleMesh& mesh, double resolution_m) {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0))
    throw std::invalid_argument("voxels: resolution must be positive");
  if (mesh.bounds().empty()) throw std::invalid_argument("voxels: the mesh is empty");
  std::vector<Eigen::Vector3i> keys;
  const Eigen::Vector3i unbounded = Eigen::Vector3i::Constant(std::numeric_limits<int>::max() / 2);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    for_each_overlap(mesh, t, Eigen::Vector3d::Zero(), resolution_m, -unbounded, unbounded,
                     [&](int i, int j, int k) { keys.emplace_back(i, j, k); });
  }
  const auto less = [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    if (a.z() != b.z()) return a.z() < b.z();
    if (a.y() != b.y()) return a.y() < b.y();
    return a.x() < b.x();
  };
  std::sort(keys.begin(), keys.end(), less);
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

bool enclosed(const RayScene& scene, const Eigen::Vector3d& p, double fraction, double range) {
  const int needed = static_cast<int>(std::ceil(fraction * 26.0 - 1e-9));
  int hits = 0, misses = 0;
  for (const auto& d : directions26()) {
    if (scene.intersect(p, d, 0.0, range)) {
      if (++hits >= needed) return true;
    } else if (++misses > 26 - needed) {
      return false;
    }
  }
  return hits >= needed;
}

VoxelGrid ground_truth_voxels(const World& world, const RayScene& scene, const GroundTruthOptions& options) {
  options.validate();
  VoxelGrid g = occupied_voxels(world.mesh, options.resolution_m, options.max_voxels);
  std::vector<std::uint8_t> memo(g.cells.size(), 0);  // 0 unknown, 1 enclosed, 2 not
  auto is_enclosed = [&](int i, int j, int k) {
    std::uint8_t& m = memo[g.index(i, j, k)];
    if (m == 0)
      m = enclosed(scene, g.centre(i, j, k), options.enclosure_fraction, options.enclosure_range_m) ? 1 : 2;
    return m == 1;
  };
  std::deque<Eigen::Vector3i> queue;
  auto try_seed = [&](const Eigen::Vector3i& v) {
    VoxelState& s = g.cells[g.index(v.x(), v.y(), v.z())];
    if (s != VoxelState::outside || !is_enclosed(v.x(), v.y(), v.z())) return;
    s = VoxelState::free;
    queue.push_back(v);
  };
  std::vector<Eigen::Vector3d> seeds = options.seeds.empty() ? world.interior_points : options.seeds;
  for (const auto& p : seeds) {
    if (auto v = g.voxel_of(p)) try_seed(*v);
  }
  if (seeds.empty()) {
    for (int k = 2; k < g.size.z(); k += 4)
      for (int j = 2; j < g.size.y(); j += 4)
        for (int i = 2; i < g.size.x(); i += 4) {
          if (g.at(i, j, k) != VoxelState::outside) continue;
          if (enclosed(scene, g.centre(i, j, k), 1.0, options.enclosure_range_m)) try_seed({i, j, k});
        }
  }
  static const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!queue.empty()) {
    const Eigen::Vector3i v = queue.front();
    queue.pop_front();
    for (const auto& d : nb) {
      const int i = v.x() + d[0], j = v.y() + d[1], k = v.z() + d[2];
      if (!g.in_grid(i, j, k)) continue;
      VoxelState& s = g.cells[g.index(i, j, k)];
      if (s != VoxelState::outside || !is_enclosed(i, j, k)) continue;
      s = VoxelState::free;
      queue.push_back({i, j, k});
    }
  }
  return g;
}

std::vector<Eigen::Vector3d> sample_interior_points(const World& world, const RayScene& scene,
                                                    std::size_t count, std::uint64_t seed,
                                                    double clearance_m) {
  std::vector<Eigen::Vector3d> out;
  std::uint64_t s = seed * 0x2545F4914F6CDD1Dull + 17;
  int hits = 0;
  if (!world.interior_points.empty()) {
    const std::size_t n = world.interior_points.size();
    for (std::size_t tries = 0; out.size() < count && tries < 20 * count + n; ++tries) {
      const Eigen::Vector3d& p = world.interior_points[splitmix(s) % n];
      if (nearest_wall(scene, p, 1e3, hits) >= clearance_m && hits == 26) out.push_back(p);
    }
    return out;
  }
  const Aabb box = scene.bounds();
  for (std::size_t tries = 0; out.size() < count && tries < 2000 * count; ++tries) {
    const Eigen::Vector3d p(box.min.x() + uniform(s) * box.size().x(),
                            box.min.y() + uniform(s) * box.size().y(),
                            box.min.z() + uniform(s) * box.size().z());
    if (nearest_wall(scene, p, 1e3, hits) >= clearance_m && hits == 26) out.push_back(p);
  }
  return out;
}

}  // namespace speleo::sim
