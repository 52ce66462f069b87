#include "speleo/occupancy/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace speleo::occupancy {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("occupancy: " + field + " " + why);
}

bool finite(const Eigen::Vector3d& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

void check_probability(double p, const char* field) {
  if (!(p > 0.0 && p < 1.0)) bad(field, "must lie in (0, 1), got " + std::to_string(p));
}

}  // namespace

Lattice::Lattice(double resolution, const Eigen::Vector3d& anchor)
    : resolution_(resolution), inverse_resolution_(1.0 / resolution), anchor_(anchor) {
  if (!(std::isfinite(resolution) && resolution > 0.0)) bad("resolution", "must be finite and > 0");
  if (!finite(anchor)) bad("lattice_anchor", "must be finite");
}

float logodds(double probability) {
  return static_cast<float>(std::log(probability / (1.0 - probability)));
}

void OccupancyGridOptions::validate() const {
  if (!(std::isfinite(resolution) && resolution > 0.0)) bad("resolution", "must be finite and > 0");
  std::uint64_t total = 1;
  for (int i = 0; i < 3; ++i) {
    if (dims[i] == 0) bad("dims", "must be >= 1 on every axis");
    total *= dims[i];
  }
  if (total > std::numeric_limits<std::uint32_t>::max()) bad("dims", "hold more voxels than a uint32 index");
  if (!finite(lattice_anchor)) bad("lattice_anchor", "must be finite");
  if (!finite(centre)) bad("centre", "must be finite");
  if ((centre - lattice_anchor).cwiseAbs().maxCoeff() / resolution > kMaxLatticeKey / 2)
    bad("centre", "is too far from the lattice anchor for this resolution");
  check_probability(prob_hit, "prob_hit");
  if (prob_hit < 0.5) bad("prob_hit", "must be >= 0.5");
  check_probability(prob_miss, "prob_miss");
  if (prob_miss > 0.5) bad("prob_miss", "must be <= 0.5");
  check_probability(clamp_min, "clamp_min");
  check_probability(clamp_max, "clamp_max");
  if (!(clamp_min < clamp_max)) bad("clamp_min", "must be < clamp_max");
  check_probability(occupied_threshold, "occupied_threshold");
  check_probability(free_threshold, "free_threshold");
  if (free_threshold > occupied_threshold) bad("free_threshold", "must be <= occupied_threshold");
}

void InsertOptions::validate() const {
  if (std::isnan(max_range) || max_range == 0.0) bad("max_range", "must be > 0, or < 0 for no limit");
}

InsertStats& InsertStats::operator+=(const InsertStats& o) {
  rays += o.rays;
  rays_truncated += o.rays_truncated;
  rays_rejected += o.rays_rejected;
  occupied_updates += o.occupied_updates;
  free_updates += o.free_updates;
  return *this;
}

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {
  options_.validate();
  lattice_ = Lattice(options_.resolution, options_.lattice_anchor);
  dims_ = options_.dims;
  hit_ = logodds(options_.prob_hit);
  miss_ = logodds(options_.prob_miss);
  clamp_min_ = logodds(options_.clamp_min);
  clamp_max_ = logodds(options_.clamp_max);
  occupied_ = logodds(options_.occupied_threshold);
  free_ = logodds(options_.free_threshold);
  const std::size_t n = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  values_.assign(n, 0.0f);
  batch_mark_.assign(n + 1, kNone);
  box_lo_ = dims_;
  for (int i = 0; i < 3; ++i)
    offset_[i] = lattice_.key(options_.centre[i], i) - static_cast<std::int32_t>(dims_[i] / 2);
  box_min_ = origin();
  box_max_ = max_corner();
}

Eigen::Vector3d OccupancyGrid::max_corner() const {
  return lattice_.corner(offset_ + VoxelKey(static_cast<std::int32_t>(dims_[0]),
                                            static_cast<std::int32_t>(dims_[1]),
                                            static_cast<std::int32_t>(dims_[2])));
}

std::array<std::uint32_t, 3> OccupancyGrid::cell(std::uint32_t index) const {
  return {index % dims_[0], (index / dims_[0]) % dims_[1], index / (dims_[0] * dims_[1])};
}

VoxelKey OccupancyGrid::key(std::uint32_t index) const {
  const auto c = cell(index);
  return offset_ + VoxelKey(static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]),
                            static_cast<std::int32_t>(c[2]));
}

std::optional<std::uint32_t> OccupancyGrid::index_of_key(const VoxelKey& key) const {
  std::uint32_t c[3];
  for (int i = 0; i < 3; ++i) {
    const std::int64_t d = static_cast<std::int64_t>(key[i]) - offset_[i];
    if (d < 0 || d >= static_cast<std::int64_t>(dims_[i])) return std::nullopt;
    c[i] = static_cast<std::uint32_t>(d);
  }
  return index(c[0], c[1], c[2]);
}

std::optional<std::uint32_t> OccupancyGrid::index_of(const Eigen::Vector3d& p) const {
  if (!finite(p)) return std::nullopt;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(lattice_.key_value(p[i], i)) > kMaxLatticeKey) return std::nullopt;
  }
  return index_of_key(lattice_.key(p));
}

void OccupancyGrid::set_log_odds(std::uint32_t index, float value) {
  if (values_[index] == value) return;
  values_[index] = value;
  record(index);
}

Occupancy OccupancyGrid::classify(float l) const {
  if (l == 0.0f) return Occupancy::unknown;
  if (l >= occupied_) return Occupancy::occupied;
  if (l < free_) return Occupancy::free;
  return Occupancy::unknown;
}

std::array<std::size_t, 3> OccupancyGrid::counts() const {
  std::array<std::size_t, 3> out{0, 0, 0};
  for (float v : values_) ++out[static_cast<std::size_t>(classify(v))];
  return out;
}

void OccupancyGrid::clear() {
  for (std::uint32_t i = 0; i < values_.size(); ++i) set_log_odds(i, 0.0f);
}

VoxelKey OccupancyGrid::recentre(const Eigen::Vector3d& centre) {
  if (!finite(centre)) bad("recentre centre", "must be finite");
  VoxelKey target;
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(lattice_.key_value(centre[i], i)) > kMaxLatticeKey / 2)
      bad("recentre centre", "is too far from the lattice anchor");
    target[i] = lattice_.key(centre[i], i) - static_cast<std::int32_t>(dims_[i] / 2);
  }
  const VoxelKey moved = target - offset_;
  shift(moved);
  return moved;
}

void OccupancyGrid::shift(const VoxelKey& cells) {
  if (cells.isZero()) return;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(static_cast<std::int64_t>(offset_[i]) + cells[i]) >
        static_cast<std::int64_t>(kMaxLatticeKey / 2))
      bad("shift", "moves the window beyond the lattice's key range");
  }
  const std::int64_t d0 = dims_[0], d1 = dims_[1], d2 = dims_[2];
  const std::int64_t sx = cells[0], sy = cells[1], sz = cells[2];

  // Re-index the change record first (it refers to the old window).
  if (recording_changes()) {
    std::vector<std::uint32_t> kept;
    kept.reserve(changed_.size());
    for (std::uint32_t idx : changed_) {
      changed_flag_[idx] = 0;
      const auto c = cell(idx);
      const std::int64_t x = c[0] - sx, y = c[1] - sy, z = c[2] - sz;
      if (x >= 0 && x < d0 && y >= 0 && y < d1 && z >= 0 && z < d2)
        kept.push_back(static_cast<std::uint32_t>(x + d0 * (y + d1 * z)));
    }
    for (std::uint32_t idx : kept) changed_flag_[idx] = 1;
    changed_ = std::move(kept);
  }

  if (std::abs(sx) >= d0 || std::abs(sy) >= d1 || std::abs(sz) >= d2) {
    std::fill(values_.begin(), values_.end(), 0.0f);
  } else {
    // New cell (x, y, z) takes old cell (x + sx, y + sy, z + sz), row by row, in place: rows are visited in
    // the order that reads every source row before it is overwritten.
    const std::int64_t row_delta = sy + d1 * sz;
    const std::int64_t rows = d1 * d2;
    const std::int64_t x_lo = std::max<std::int64_t>(0, -sx), x_hi = std::min<std::int64_t>(d0, d0 - sx);
    float* data = values_.data();
    for (std::int64_t r = 0; r < rows; ++r) {
      const std::int64_t row = row_delta > 0 ? r : rows - 1 - r;
      const std::int64_t y = row % d1, z = row / d1;
      float* dst = data + row * d0;
      const std::int64_t ys = y + sy, zs = z + sz;
      if (ys < 0 || ys >= d1 || zs < 0 || zs >= d2) {
        std::fill(dst, dst + d0, 0.0f);
        continue;
      }
      const float* src = data + (ys + d1 * zs) * d0;
      std::memmove(dst + x_lo, src + x_lo + sx, static_cast<std::size_t>(x_hi - x_lo) * sizeof(float));
      std::fill(dst, dst + x_lo, 0.0f);
      std::fill(dst + x_hi, dst + d0, 0.0f);
    }
  }
  offset_ += cells;
  box_min_ = origin();
  box_max_ = max_corner();
}

void OccupancyGrid::mark_changes() {
  if (changed_flag_.empty()) {
    changed_flag_.assign(values_.size(), 0);
  } else {
    for (std::uint32_t idx : changed_) changed_flag_[idx] = 0;
  }
  changed_.clear();
}

void OccupancyGrid::stop_recording_changes() {
  changed_flag_ = {};
  changed_ = {};
}

ChangeSet OccupancyGrid::changes() const {
  ChangeSet out;
  out.resolution = lattice_.resolution();
  out.lattice_anchor = lattice_.anchor();
  out.dims = dims_;
  out.offset = offset_;
  std::vector<std::uint32_t> sorted = changed_;
  std::sort(sorted.begin(), sorted.end());
  out.cells.reserve(sorted.size());
  for (std::uint32_t idx : sorted) out.cells.push_back({idx, values_[idx]});
  return out;
}

void OccupancyGrid::apply_changes(const ChangeSet& changes) {
  if (changes.resolution != lattice_.resolution()) bad("change set resolution", "differs from the grid's");
  if (changes.lattice_anchor != lattice_.anchor())
    bad("change set lattice_anchor", "differs from the grid's");
  if (changes.dims != dims_) bad("change set dims", "differ from the grid's");
  for (const CellChange& c : changes.cells) {
    if (c.index >= values_.size()) bad("change set index", std::to_string(c.index) + " is out of range");
  }
  move_to(changes.offset);
  for (const CellChange& c : changes.cells) set_log_odds(c.index, c.log_odds);
}

}  // namespace speleo::occupancy
