/// @file global_map.cpp
/// @brief Fusing keyframes into the global map; mixture, bounds, sampling and occupancy queries.

#include "speleo/mothership/global_map.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

namespace speleo::mothership {
namespace {

void fnv(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
}

/// Draws @p n points from component @p c.
void draw(const MapComponent& c, std::size_t n, std::mt19937_64& rng, std::vector<Eigen::Vector3f>& out) {
  const Eigen::LLT<Eigen::Matrix3d> llt(c.cov.cast<double>());
  const Eigen::Matrix3d l = llt.matrixL();
  const Eigen::Vector3d mu = c.mean.cast<double>();
  std::normal_distribution<double> normal;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
    out.push_back((mu + l * z).cast<float>());
  }
}

}  // namespace

void Box::extend(const Eigen::Vector3f& p) {
  if (empty()) {
    min = max = p;
    return;
  }
  min = min.cwiseMin(p);
  max = max.cwiseMax(p);
}

gmm::KeyframeGmm MapData::mixture(std::optional<std::uint32_t> robot_id) const {
  double total = 0.0;
  for (const MapComponent& c : components) {
    if (!robot_id || c.robot_id == *robot_id) total += c.mass;
  }
  std::vector<gmm::Gaussian> out;
  for (const MapComponent& c : components) {
    if (robot_id && c.robot_id != *robot_id) continue;
    out.push_back({static_cast<float>(c.mass / total), c.mean, c.cov});
  }
  std::uint64_t support = 0;
  for (const KeyframeRecord& k : keyframes) {
    if (!robot_id || k.robot_id == *robot_id) support += k.support;
  }
  gmm::GaussianMixture mix(std::move(out),
                           static_cast<std::uint32_t>(std::min<std::uint64_t>(support, UINT32_MAX)));
  mix.normalise_weights();
  return {std::move(mix), geometry::Pose()};
}

Box MapData::mean_bounds() const {
  Box b;
  for (const MapComponent& c : components) b.extend(c.mean);
  return b;
}

Box MapData::bounds() const {
  Box b = mean_bounds();
  for (const KeyframeRecord& k : keyframes) b.extend(k.origin);
  return b;
}

std::uint64_t MapData::digest() const {
  std::uint64_t h = 14695981039346656037ull;
  for (const MapComponent& c : components) {
    fnv(h, c.mean.data(), sizeof(float) * 3);
    fnv(h, c.cov.data(), sizeof(float) * 9);
    fnv(h, &c.mass, sizeof c.mass);
    fnv(h, &c.keyframe, sizeof c.keyframe);
    fnv(h, &c.robot_id, sizeof c.robot_id);
    fnv(h, &c.merges, sizeof c.merges);
  }
  for (const KeyframeRecord& k : keyframes) {
    fnv(h, &k.robot_id, sizeof k.robot_id);
    fnv(h, &k.sequence_number, sizeof k.sequence_number);
    fnv(h, &k.stamp_ns, sizeof k.stamp_ns);
    fnv(h, k.origin.data(), sizeof(float) * 3);
    fnv(h, &k.support, sizeof k.support);
  }
  return h;
}

SampledPoints sample_points(const MapData& map, std::size_t count, std::mt19937_64& rng,
                            std::optional<std::uint32_t> robot_id) {
  SampledPoints out;
  std::vector<double> masses;
  std::vector<std::uint32_t> index;
  for (std::uint32_t i = 0; i < map.components.size(); ++i) {
    const MapComponent& c = map.components[i];
    if (robot_id && c.robot_id != *robot_id) continue;
    masses.push_back(c.mass);
    index.push_back(i);
  }
  if (masses.empty() || count == 0) return out;
  // Counts per component by mass (multinomial), then draw each component's points together.
  std::discrete_distribution<std::size_t> pick(masses.begin(), masses.end());
  std::vector<std::size_t> per(masses.size(), 0);
  for (std::size_t i = 0; i < count; ++i) ++per[pick(rng)];
  out.points.reserve(count);
  out.robot_ids.reserve(count);
  for (std::size_t k = 0; k < per.size(); ++k) {
    if (per[k] == 0) continue;
    const MapComponent& c = map.components[index[k]];
    draw(c, per[k], rng, out.points);
    out.robot_ids.insert(out.robot_ids.end(), per[k], c.robot_id);
  }
  return out;
}

occupancy::OccupancyGrid occupancy_in_box(const MapData& map, const OccupancyQuery& q) {
  if (!(q.resolution > 0.0)) throw std::invalid_argument("occupancy query: resolution must be > 0");
  if ((q.min.array() >= q.max.array()).any()) throw std::invalid_argument("occupancy query: empty box");
  occupancy::OccupancyGridOptions go;
  go.resolution = q.resolution;
  double voxels = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil((q.max[a] - q.min[a]) / q.resolution) + 1.0;
    go.dims[static_cast<std::size_t>(a)] = static_cast<std::uint32_t>(cells);
    voxels *= cells;
  }
  if (voxels > static_cast<double>(q.max_voxels))
    throw std::invalid_argument("occupancy query: " + std::to_string(static_cast<std::uint64_t>(voxels)) +
                                " voxels is over the limit of " + std::to_string(q.max_voxels));
  go.centre = 0.5 * (q.min + q.max);
  go.lattice_anchor = q.lattice_anchor;
  occupancy::OccupancyGrid grid(go);

  // Components by keyframe (the keyframe whose sensor origin raytraces them).
  std::map<std::uint32_t, std::vector<std::uint32_t>> by_keyframe;
  for (std::uint32_t i = 0; i < map.components.size(); ++i) {
    const MapComponent& c = map.components[i];
    if (q.robot_id && c.robot_id != *q.robot_id) continue;
    by_keyframe[c.keyframe].push_back(i);
  }
  std::mt19937_64 rng(q.seed);
  occupancy::InsertOptions io;
  io.max_range = q.max_range;
  std::vector<Eigen::Vector3f> points;
  for (const auto& [kf, members] : by_keyframe) {
    double wanted = 0.0;
    for (const std::uint32_t i : members) wanted += map.components[i].mass / map.components[i].merges;
    const double scale = q.max_points_per_keyframe > 0 && wanted > q.max_points_per_keyframe
                             ? q.max_points_per_keyframe / wanted
                             : 1.0;
    points.clear();
    for (const std::uint32_t i : members) {
      const MapComponent& c = map.components[i];
      const auto n = static_cast<std::size_t>(std::llround(scale * c.mass / c.merges));
      draw(c, n, rng, points);
    }
    if (!points.empty()) (void)grid.insert_points(map.keyframes[kf].origin, points, io);
  }
  return grid;
}

FuseStats GlobalMap::add_keyframe(std::uint32_t robot_id, std::uint64_t sequence_number,
                                  std::uint64_t stamp_ns, const gmm::KeyframeGmm& kf) {
  KeyframeRecord rec;
  rec.robot_id = robot_id;
  rec.sequence_number = sequence_number;
  rec.stamp_ns = stamp_ns;
  rec.origin = kf.sensor_pose.translation().cast<float>();
  rec.support = kf.mixture.support_size();
  rec.components_in = static_cast<std::uint32_t>(kf.mixture.size());
  const auto index = static_cast<std::uint32_t>(data_.keyframes.size());
  const double support = std::max<double>(1.0, kf.mixture.support_size());
  FuseStats stats;
  const auto& gs = kf.mixture.components();
  for (std::size_t i = 0; i < gs.size(); ++i) {
    // Overlap the cache misses of the next lookups: table slots two components ahead, candidates one ahead.
    if (i + 2 < gs.size()) reducer_.prefetch(gs[i + 2].mean);
    if (i + 1 < gs.size()) reducer_.prefetch_cells(gs[i + 1].mean);
    const gmm::Gaussian& g = gs[i];
    MapComponent c;
    c.mean = g.mean;
    c.cov = g.cov;
    c.mass = static_cast<double>(g.weight) * support;
    c.keyframe = index;
    c.robot_id = robot_id;
    if (!(c.mass > 0.0) || !refresh_derived(c)) continue;  // a zero-weight component carries nothing
    if (reducer_.insert(data_.components, c)) {
      ++stats.merged;
    } else {
      ++stats.added;
    }
  }
  rec.components_added = stats.added;
  data_.keyframes.push_back(rec);
  return stats;
}

std::size_t GlobalMap::memory_bytes() const {
  return data_.components.capacity() * sizeof(MapComponent) +
         data_.keyframes.capacity() * sizeof(KeyframeRecord) + reducer_.memory_bytes();
}

}  // namespace speleo::mothership
