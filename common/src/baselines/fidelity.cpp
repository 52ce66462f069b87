#include "speleo/baselines/fidelity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace speleo::baselines {

occupancy::VoxelKey unpack_key(std::uint64_t packed) {
  constexpr std::int64_t bias = 1 << 20;
  constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  return {static_cast<std::int32_t>(static_cast<std::int64_t>(packed & mask) - bias),
          static_cast<std::int32_t>(static_cast<std::int64_t>((packed >> 21) & mask) - bias),
          static_cast<std::int32_t>(static_cast<std::int64_t>((packed >> 42) & mask) - bias)};
}

void VoxelSet::normalise() {
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
}

VoxelSet voxels_of_points(std::span<const Eigen::Vector3f> points, const occupancy::Lattice& lattice) {
  VoxelSet out;
  out.keys.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    for (int i = 0; i < 3; ++i) {
      if (std::fabs(lattice.key_value(p[i], i)) > kMaxPackedKey)
        throw std::invalid_argument("voxels_of_points: a point lies beyond the packed key range");
    }
    const occupancy::VoxelKey k = lattice.key(p);
    out.keys.push_back(pack_key(k.x(), k.y(), k.z()));
  }
  out.normalise();
  return out;
}

VoxelSet occupied_voxels(const occupancy::OccupancyGrid& grid) {
  VoxelSet out;
  const auto& dims = grid.dims();
  const occupancy::VoxelKey& offset = grid.offset();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(static_cast<std::int64_t>(offset[i])) + dims[static_cast<std::size_t>(i)] > kMaxPackedKey)
      throw std::invalid_argument("occupied_voxels: the grid window lies beyond the packed key range");
  }
  std::uint32_t index = 0;
  for (std::uint32_t z = 0; z < dims[2]; ++z) {
    for (std::uint32_t y = 0; y < dims[1]; ++y) {
      for (std::uint32_t x = 0; x < dims[0]; ++x, ++index) {
        if (grid.occupancy(index) != occupancy::Occupancy::occupied) continue;
        out.keys.push_back(pack_key(offset.x() + static_cast<std::int32_t>(x),
                                    offset.y() + static_cast<std::int32_t>(y),
                                    offset.z() + static_cast<std::int32_t>(z)));
      }
    }
  }
  out.normalise();  // already ascending (z, y, x order matches the packing); kept for safety
  return out;
}

OccupancyScores score_occupancy(const VoxelSet& predicted, const VoxelSet& truth) {
  OccupancyScores s;
  std::size_t i = 0, j = 0;
  const auto& p = predicted.keys;
  const auto& t = truth.keys;
  while (i < p.size() && j < t.size()) {
    if (p[i] == t[j]) {
      ++s.true_positives;
      ++i;
      ++j;
    } else if (p[i] < t[j]) {
      ++s.false_positives;
      ++i;
    } else {
      ++s.false_negatives;
      ++j;
    }
  }
  s.false_positives += p.size() - i;
  s.false_negatives += t.size() - j;
  const auto tp = static_cast<double>(s.true_positives);
  const auto fp = static_cast<double>(s.false_positives);
  const auto fn = static_cast<double>(s.false_negatives);
  s.precision = tp + fp > 0 ? tp / (tp + fp) : 0.0;
  s.recall = tp + fn > 0 ? tp / (tp + fn) : 0.0;
  s.f1 = (tp + fp + fn) > 0 ? 2.0 * tp / (2.0 * tp + fp + fn) : 1.0;
  return s;
}

// k-d tree ----------------------------------------------------------------------------------------------

namespace {
constexpr std::uint32_t kLeafSize = 8;
}

KdTree::KdTree(std::span<const Eigen::Vector3f> points) {
  points_.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) points_.push_back(p);
  }
  if (points_.size() > std::numeric_limits<std::uint32_t>::max() / 2)
    throw std::invalid_argument("KdTree: too many points");
  nodes_.reserve(2 * points_.size() / kLeafSize + 2);
  if (!points_.empty()) build(0, static_cast<std::uint32_t>(points_.size()), 0);
}

std::int32_t KdTree::build(std::uint32_t begin, std::uint32_t end, int depth) {
  const auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(Node{begin, end});
  if (end - begin <= kLeafSize) return id;
  // Split the widest axis at the median.
  Eigen::Vector3f lo = points_[begin], hi = points_[begin];
  for (std::uint32_t i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(points_[i]);
    hi = hi.cwiseMax(points_[i]);
  }
  int axis = 0;
  const Eigen::Vector3f extent = hi - lo;
  if (extent[1] > extent[axis]) axis = 1;
  if (extent[2] > extent[axis]) axis = 2;
  const std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(points_.begin() + begin, points_.begin() + mid, points_.begin() + end,
                   [axis](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a[axis] < b[axis]; });
  const float split = points_[mid][axis];
  const std::int32_t left = build(begin, mid, depth + 1);
  const std::int32_t right = build(mid, end, depth + 1);
  nodes_[static_cast<std::size_t>(id)].axis = axis;
  nodes_[static_cast<std::size_t>(id)].split = split;
  nodes_[static_cast<std::size_t>(id)].left = left;
  nodes_[static_cast<std::size_t>(id)].right = right;
  return id;
}

void KdTree::search(std::int32_t id, const Eigen::Vector3f& q, double& best) const {
  const Node& n = nodes_[static_cast<std::size_t>(id)];
  if (n.left < 0) {
    for (std::uint32_t i = n.begin; i < n.end; ++i) {
      const Eigen::Vector3d d = (points_[i] - q).cast<double>();
      best = std::min(best, d.squaredNorm());
    }
    return;
  }
  // Left holds points with coordinate <= split, right those >= split.
  const double delta = static_cast<double>(q[n.axis]) - static_cast<double>(n.split);
  const std::int32_t near = delta < 0.0 ? n.left : n.right;
  const std::int32_t far = delta < 0.0 ? n.right : n.left;
  search(near, q, best);
  if (delta * delta < best) search(far, q, best);
}

double KdTree::nearest_squared_distance(const Eigen::Vector3f& q) const {
  double best = std::numeric_limits<double>::infinity();
  if (!nodes_.empty()) search(0, q, best);
  return best;
}

ChamferDistance chamfer_distance(std::span<const Eigen::Vector3f> a, std::span<const Eigen::Vector3f> b) {
  const KdTree ta(a), tb(b);
  if (ta.size() == 0 || tb.size() == 0)
    throw std::invalid_argument("chamfer_distance: a cloud has no finite point");
  auto one_side = [](std::span<const Eigen::Vector3f> from, const KdTree& to) {
    double sum = 0.0;
    std::size_t n = 0;
    for (const auto& p : from) {
      if (!p.allFinite()) continue;
      sum += std::sqrt(to.nearest_squared_distance(p));
      ++n;
    }
    return sum / static_cast<double>(n);
  };
  ChamferDistance c;
  c.a_to_b = one_side(a, tb);
  c.b_to_a = one_side(b, ta);
  c.symmetric = c.a_to_b + c.b_to_a;
  return c;
}

}  // namespace speleo::baselines
