#include "speleo/occupancy/sparse_occupancy_map.hpp"

#include <algorithm>
#include <cmath>

#include "speleo/occupancy/detail/log_odds_update.hpp"

namespace speleo::occupancy {
namespace {

constexpr int kBlockBits = 3;
constexpr std::int32_t kBlockEdge = 1 << kBlockBits;
constexpr std::size_t kBlockCells = kBlockEdge * kBlockEdge * kBlockEdge;
constexpr std::uint8_t kNone = 0, kFree = 1, kHit = 2;
constexpr std::int64_t kBlockBias = std::int64_t{1} << 20;  // block keys lie within +-2^20

[[nodiscard]] bool finite(const Eigen::Vector3f& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

[[nodiscard]] bool in_range(const Lattice& lattice, const Eigen::Vector3f& p) {
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(lattice.key_value(p[i], i)) > kSparseMaxKey) return false;
  }
  return true;
}

/// (z, y, x) order as one integer (keys within +-2^20).
[[nodiscard]] std::uint64_t order_of(const VoxelKey& k) {
  constexpr std::int64_t bias = std::int64_t{1} << 20;
  return (static_cast<std::uint64_t>(k.z() + bias) << 42) | (static_cast<std::uint64_t>(k.y() + bias) << 21) |
         static_cast<std::uint64_t>(k.x() + bias);
}

void sort_keys(std::vector<KeyedLogOdds>& v) {
  std::vector<std::pair<std::uint64_t, float>> tmp;
  tmp.reserve(v.size());
  for (const auto& c : v) tmp.emplace_back(order_of(c.key), c.log_odds);
  std::sort(tmp.begin(), tmp.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  constexpr std::int64_t bias = std::int64_t{1} << 20;
  constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  for (std::size_t i = 0; i < tmp.size(); ++i) {
    const std::uint64_t o = tmp[i].first;
    v[i].key = VoxelKey(static_cast<std::int32_t>(static_cast<std::int64_t>(o & mask) - bias),
                        static_cast<std::int32_t>(static_cast<std::int64_t>((o >> 21) & mask) - bias),
                        static_cast<std::int32_t>(static_cast<std::int64_t>(o >> 42) - bias));
    v[i].log_odds = tmp[i].second;
  }
}

[[nodiscard]] std::uint64_t block_id(const std::int32_t key[3]) {
  std::uint64_t id = 0;
  for (int i = 2; i >= 0; --i)
    id = (id << 21) | static_cast<std::uint64_t>((key[i] >> kBlockBits) + kBlockBias);
  return id;
}

[[nodiscard]] std::uint16_t cell_of(const std::int32_t key[3]) {
  const auto l = [&](int i) { return static_cast<std::uint16_t>(key[i] & (kBlockEdge - 1)); };
  return static_cast<std::uint16_t>(l(0) | (l(1) << kBlockBits) | (l(2) << (2 * kBlockBits)));
}

}  // namespace

struct SparseOccupancyMap::Block {
  VoxelKey base;  ///< key of cell 0
  float values[kBlockCells] = {};
  std::uint8_t marks[kBlockCells] = {};
  [[nodiscard]] VoxelKey key(std::uint16_t cell) const {
    return base + VoxelKey(cell & (kBlockEdge - 1), (cell >> kBlockBits) & (kBlockEdge - 1),
                           cell >> (2 * kBlockBits));
  }
};

SparseOccupancyMap::SparseOccupancyMap(const OccupancyGridOptions& options) {
  OccupancyGridOptions o = options;
  o.dims = {1, 1, 1};
  o.centre = o.lattice_anchor;
  o.validate();
  lattice_ = Lattice(o.resolution, o.lattice_anchor);
  hit_ = logodds(o.prob_hit);
  miss_ = logodds(o.prob_miss);
  clamp_min_ = logodds(o.clamp_min);
  clamp_max_ = logodds(o.clamp_max);
  occupied_ = logodds(o.occupied_threshold);
  free_ = logodds(o.free_threshold);
}

SparseOccupancyMap::~SparseOccupancyMap() = default;
SparseOccupancyMap::SparseOccupancyMap(SparseOccupancyMap&&) noexcept = default;
SparseOccupancyMap& SparseOccupancyMap::operator=(SparseOccupancyMap&&) noexcept = default;

SparseOccupancyMap::Block* SparseOccupancyMap::block_for(const std::int32_t key[3]) {
  const std::uint64_t id = block_id(key);
  if (id == cached_id_) return cached_;
  auto& slot = blocks_[id];
  if (!slot) {
    slot = std::make_unique<Block>();
    for (int i = 0; i < 3; ++i) slot->base[i] = (key[i] >> kBlockBits) * kBlockEdge;
  }
  cached_id_ = id;
  cached_ = slot.get();
  return cached_;
}

void SparseOccupancyMap::mark(const std::int32_t key[3], bool hit) {
  Block* b = block_for(key);
  const std::uint16_t c = cell_of(key);
  std::uint8_t& m = b->marks[c];
  if (m == kNone) touched_.push_back({b, c});
  if (hit) {
    m = kHit;
  } else if (m == kNone) {
    m = kFree;
  }
}

void SparseOccupancyMap::trace(const Eigen::Vector3f& origin, const Eigen::Vector3f& end, bool hit) {
  traverse_ray(lattice_, origin, end, [&](const std::int32_t* key) {
    mark(key, false);
    return true;
  });
  if (hit) {
    const VoxelKey k = lattice_.key(end);
    mark(k.data(), true);
  }
}

InsertStats SparseOccupancyMap::insert_points(const Eigen::Vector3f& origin,
                                              std::span<const Eigen::Vector3f> points,
                                              const InsertOptions& options) {
  options.validate();
  InsertStats stats;
  changes_.clear();
  if (!finite(origin) || !in_range(lattice_, origin)) {
    stats.rays_rejected = points.size();
    return stats;
  }
  const bool limited = options.max_range >= 0.0;
  const float max_range_f = static_cast<float>(options.max_range);
  for (const Eigen::Vector3f& p : points) {
    if (!finite(p) || !in_range(lattice_, p)) {
      ++stats.rays_rejected;
      continue;
    }
    ++stats.rays;
    // As OccupancyGrid::insert_points (octomap's float arithmetic).
    const float dx = p.x() - origin.x(), dy = p.y() - origin.y(), dz = p.z() - origin.z();
    const double range = std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
    if (!limited || range <= options.max_range) {
      trace(origin, p, true);
    } else {
      const float inv = static_cast<float>(range);
      const Eigen::Vector3f new_end(origin.x() + (dx / inv) * max_range_f,
                                    origin.y() + (dy / inv) * max_range_f,
                                    origin.z() + (dz / inv) * max_range_f);
      ++stats.rays_truncated;
      if (in_range(lattice_, new_end)) trace(origin, new_end, false);
    }
  }
  commit_batch(stats);
  return stats;
}

void SparseOccupancyMap::commit_batch(InsertStats& stats) {
  for (const Touched& t : touched_) {
    std::uint8_t& m = t.block->marks[t.cell];
    const bool hit = m == kHit;
    m = kNone;
    float& value = t.block->values[t.cell];
    const float before = value;
    ++(hit ? stats.occupied_updates : stats.free_updates);
    const float v = detail::updated_log_odds(before, hit, hit_, miss_, clamp_min_, clamp_max_);
    if (v != before) {
      value = v;
      changes_.push_back({t.block->key(t.cell), v});
    }
  }
  touched_.clear();
  sort_keys(changes_);
}

float SparseOccupancyMap::log_odds(const VoxelKey& key) const {
  for (int i = 0; i < 3; ++i) {
    if (std::abs(key[i]) > kSparseMaxKey) return 0.0f;
  }
  const auto it = blocks_.find(block_id(key.data()));
  return it == blocks_.end() ? 0.0f : it->second->values[cell_of(key.data())];
}

Occupancy SparseOccupancyMap::classify(float l) const {
  if (l == 0.0f) return Occupancy::unknown;
  if (l >= occupied_) return Occupancy::occupied;
  if (l < free_) return Occupancy::free;
  return Occupancy::unknown;
}

std::vector<KeyedLogOdds> SparseOccupancyMap::known_voxels() const {
  std::vector<KeyedLogOdds> out;
  for (const auto& [id, b] : blocks_) {
    for (std::size_t c = 0; c < kBlockCells; ++c) {
      if (b->values[c] != 0.0f) out.push_back({b->key(static_cast<std::uint16_t>(c)), b->values[c]});
    }
  }
  sort_keys(out);
  return out;
}

std::array<std::size_t, 3> SparseOccupancyMap::counts() const {
  std::array<std::size_t, 3> out{0, 0, 0};
  for (const auto& [id, b] : blocks_) {
    for (float v : b->values) ++out[static_cast<std::size_t>(classify(v))];
  }
  return out;
}

std::size_t SparseOccupancyMap::memory_bytes() const {
  return blocks_.size() * (sizeof(Block) + sizeof(std::uint64_t) + sizeof(void*) * 2);
}

}  // namespace speleo::occupancy
