/// @file component_reducer.cpp
/// @brief Runnalls merge cost, moment-preserving merge, spatial hash (see component_reducer.hpp).

#include "speleo/mothership/component_reducer.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace speleo::mothership {
namespace {

constexpr std::int64_t kBias = 1 << 20;

[[nodiscard]] std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  const auto c = [](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kBias, 0, 2 * kBias - 1));
  };
  return (c(z) << 42) | (c(y) << 21) | c(x);
}

/// splitmix64's finaliser: spreads the packed cell keys over the table's slots.
[[nodiscard]] std::size_t mix(std::uint64_t key) {
  key ^= key >> 31;
  key *= 0x7fb5d329728ea185ull;
  key ^= key >> 27;
  key *= 0x81dadef4bc2dd44dull;
  key ^= key >> 33;
  return static_cast<std::size_t>(key);
}

}  // namespace

bool refresh_derived(MapComponent& c) {
  const Eigen::Matrix3d cov = c.cov.cast<double>();
  const Eigen::LLT<Eigen::Matrix3d> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  c.log_det = static_cast<float>(2.0 * (std::log(l(0, 0)) + std::log(l(1, 1)) + std::log(l(2, 2))));
  c.trace = static_cast<float>(cov.trace());
  return std::isfinite(c.log_det);
}

double merge_cost(const MapComponent& i, const MapComponent& j) {
  const double a = i.mass / (i.mass + j.mass);
  const double b = 1.0 - a;
  const Eigen::Vector3d d = (i.mean - j.mean).cast<double>();
  const Eigen::Matrix3d s =
      a * i.cov.cast<double>() + b * j.cov.cast<double>() + (a * b) * (d * d.transpose());
  const double det = s.determinant();
  if (!(det > 0.0)) return std::numeric_limits<double>::infinity();
  return 0.5 * (std::log(det) - a * static_cast<double>(i.log_det) - b * static_cast<double>(j.log_det));
}

void merge_into(MapComponent& i, const MapComponent& j) {
  const double m = i.mass + j.mass;
  const double a = i.mass / m;
  const double b = 1.0 - a;
  const Eigen::Vector3d mi = i.mean.cast<double>();
  const Eigen::Vector3d mj = j.mean.cast<double>();
  const Eigen::Vector3d d = mi - mj;
  const Eigen::Matrix3d s =
      a * i.cov.cast<double>() + b * j.cov.cast<double>() + (a * b) * (d * d.transpose());
  i.mean = (a * mi + b * mj).cast<float>();
  Eigen::Matrix3f cov = s.cast<float>();
  cov = 0.5f * (cov + cov.transpose()).eval();
  i.cov = cov;
  if (j.mass > i.mass) {
    i.keyframe = j.keyframe;
    i.robot_id = j.robot_id;
  }
  i.mass = m;
  i.merges += j.merges;
  (void)refresh_derived(i);  // a convex combination of PD matrices plus a PSD term stays PD
}

std::uint64_t ComponentReducer::cell_of(const Eigen::Vector3f& p) const {
  const double inv = 1.0 / options_.hash_cell_m;
  return pack(static_cast<std::int64_t>(std::floor(p.x() * inv)),
              static_cast<std::int64_t>(std::floor(p.y() * inv)),
              static_cast<std::int64_t>(std::floor(p.z() * inv)));
}

std::array<std::uint64_t, 8> ComponentReducer::nearest_cells(const Eigen::Vector3f& mean) const {
  // The 2 x 2 x 2 cells nearest to the mean: they hold every mean within half a cell of it (the gate keeps
  // candidates closer than that for the covariances a keyframe carries; a farther one is only not merged).
  const double inv = 1.0 / options_.hash_cell_m;
  std::array<std::int64_t, 3> lo{};
  for (int a = 0; a < 3; ++a) {
    const double u = static_cast<double>(mean[a]) * inv;
    const double f = std::floor(u);
    lo[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(f) - (u - f < 0.5 ? 1 : 0);
  }
  std::array<std::uint64_t, 8> keys{};
  for (int n = 0; n < 8; ++n)
    keys[static_cast<std::size_t>(n)] = pack(lo[0] + (n & 1), lo[1] + ((n >> 1) & 1), lo[2] + ((n >> 2) & 1));
  return keys;
}

void ComponentReducer::prefetch(const Eigen::Vector3f& mean) const {
  if (!options_.enabled || slots_.empty()) return;
  const std::size_t mask = slots_.size() - 1;
  for (const std::uint64_t key : nearest_cells(mean)) __builtin_prefetch(&slots_[mix(key) & mask]);
}

void ComponentReducer::prefetch_cells(const Eigen::Vector3f& mean) {
  if (!options_.enabled || slots_.empty()) return;
  for (const std::uint64_t key : nearest_cells(mean)) {
    const Cell* c = find_cell(key);
    if (c == nullptr || c->empty()) continue;
    const auto* data = reinterpret_cast<const char*>(c->data());
    const std::size_t bytes = c->size() * sizeof(Candidate);
    for (std::size_t off = 0; off < bytes && off < 256; off += 64) __builtin_prefetch(data + off);
  }
}

ComponentReducer::Cell* ComponentReducer::find_cell(std::uint64_t key) {
  if (slots_.empty()) return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = mix(key) & mask;; s = (s + 1) & mask) {
    Slot& slot = slots_[s];
    if (!slot.used) return nullptr;
    if (slot.key == key) return &slot.cell;
  }
}

ComponentReducer::Cell& ComponentReducer::cell(std::uint64_t key) {
  if (Cell* found = find_cell(key)) return *found;
  if (2 * (cell_count_ + 1) > slots_.size()) grow_table();
  const std::size_t mask = slots_.size() - 1;
  std::size_t s = mix(key) & mask;
  while (slots_[s].used) s = (s + 1) & mask;
  ++cell_count_;
  slots_[s].used = true;
  slots_[s].key = key;
  return slots_[s].cell;
}

void ComponentReducer::grow_table() {
  std::vector<Slot> old = std::move(slots_);
  slots_ = std::vector<Slot>(std::max<std::size_t>(1024, 2 * old.size()));
  const std::size_t mask = slots_.size() - 1;
  for (Slot& o : old) {
    if (!o.used) continue;
    std::size_t s = mix(o.key) & mask;
    while (slots_[s].used) s = (s + 1) & mask;
    slots_[s] = std::move(o);
  }
}

void ComponentReducer::update(const MapComponent& c, std::uint32_t index, std::uint64_t old_cell) {
  Cell& from = *find_cell(old_cell);  // the component is in its cell (insert put it there)
  const auto it =
      std::find_if(from.begin(), from.end(), [&](const Candidate& k) { return k.index == index; });
  const Candidate updated{c.mean, c.trace, c.keyframe, index};
  if (c.cell == old_cell) {
    *it = updated;
    return;
  }
  from.erase(it);  // keeps the order (ties are broken by index anyway)
  cell(c.cell).push_back(updated);
}

std::size_t ComponentReducer::memory_bytes() const {
  std::size_t bytes = slots_.capacity() * sizeof(Slot) + survivors_.capacity() * sizeof(std::uint32_t);
  for (const Slot& s : slots_) bytes += s.cell.capacity() * sizeof(Candidate);
  return bytes;
}

bool ComponentReducer::insert(std::vector<MapComponent>& components, MapComponent c) {
  c.cell = cell_of(c.mean);
  if (options_.enabled) {
    // Three passes, so that the cache misses of each overlap: the 8 cells, the gate over their candidates
    // (collecting survivors), then the merge cost of each survivor (ties to the lowest index: the order of
    // the passes does not change the decision).
    const std::array<std::uint64_t, 8> keys = nearest_cells(c.mean);
    std::array<const Cell*, 8> cells{};
    for (std::size_t n = 0; n < 8; ++n) {
      cells[n] = find_cell(keys[n]);
      if (cells[n] != nullptr && !cells[n]->empty()) __builtin_prefetch(cells[n]->data());
    }
    const auto gate = static_cast<float>(options_.max_mahalanobis);
    survivors_.clear();
    for (const Cell* found : cells) {
      if (found == nullptr) continue;
      for (const Candidate& e : *found) {
        if (e.keyframe == c.keyframe) continue;
        const float d2 = (e.mean - c.mean).squaredNorm();
        if (d2 > gate * (e.trace + c.trace)) continue;
        survivors_.push_back(e.index);
        __builtin_prefetch(&components[e.index]);
        __builtin_prefetch(reinterpret_cast<const char*>(&components[e.index]) + 63);
      }
    }
    double best_cost = 0.0;
    std::int64_t best = -1;
    for (const std::uint32_t k : survivors_) {
      const double cost = merge_cost(components[k], c);
      if (cost <= options_.max_divergence &&
          (best < 0 || cost < best_cost || (cost == best_cost && k < best))) {
        best_cost = cost;
        best = k;
      }
    }
    if (best >= 0) {
      const auto index = static_cast<std::uint32_t>(best);
      MapComponent& e = components[index];
      merge_into(e, c);
      const std::uint64_t old_cell = e.cell;
      e.cell = cell_of(e.mean);
      update(e, index, old_cell);
      return true;
    }
  }
  const auto index = static_cast<std::uint32_t>(components.size());
  cell(c.cell).push_back({c.mean, c.trace, c.keyframe, index});
  components.push_back(c);
  return false;
}

}  // namespace speleo::mothership
