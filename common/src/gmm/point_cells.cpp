#include "speleo/gmm/detail/point_cells.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace speleo::gmm::detail {
namespace {

/// Running sums of one cell, in double, relative to the cloud's centroid.
struct CellSums {
  double n = 0.0;
  double s[3] = {0, 0, 0};
  double ss[6] = {0, 0, 0, 0, 0, 0};  // xx xy xz yy yz zz

  void add(const CellSums& o) {
    n += o.n;
    for (int i = 0; i < 3; ++i) s[i] += o.s[i];
    for (int i = 0; i < 6; ++i) ss[i] += o.ss[i];
  }
  void add_point(double x, double y, double z) {
    n += 1.0;
    s[0] += x, s[1] += y, s[2] += z;
    ss[0] += x * x, ss[1] += x * y, ss[2] += x * z, ss[3] += y * y, ss[4] += y * z, ss[5] += z * z;
  }
  [[nodiscard]] Eigen::Vector3d mean() const { return Eigen::Vector3d(s[0], s[1], s[2]) / n; }
};

std::uint64_t voxel_key(const Eigen::Vector3d& p, double inv_size) {
  // 21 bits per axis, offset so that negative indices stay positive (2^20 voxels either side).
  auto axis = [&](double v) {
    const auto i = static_cast<std::int64_t>(std::floor(v * inv_size)) + (1 << 20);
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(i, 0, (1 << 21) - 1));
  };
  return axis(p.x()) | (axis(p.y()) << 21) | (axis(p.z()) << 42);
}

/// Open-addressing hash from voxel key to cell index.
class VoxelTable {
 public:
  /// Empties the table, sized for @p expected keys (storage is kept between calls).
  void reset(std::size_t expected) {
    std::size_t cap = 16;
    while (cap < 2 * expected) cap <<= 1;
    keys_.assign(cap, kEmpty);
    slots_.resize(cap);
    mask_ = cap - 1;
  }
  /// Index of the key's cell, creating it as @p next when new (returns whether it was created).
  std::uint32_t find_or_insert(std::uint64_t key, std::uint32_t next, bool& created) {
    // Spatial hash that keeps x-neighbours in neighbouring slots: depth images are scanned row by row,
    // so consecutive points mostly step along x, and their probes stay in cache.
    const std::uint64_t ix = key & 0x1FFFFF, iy = (key >> 21) & 0x1FFFFF, iz = key >> 42;
    std::size_t h = static_cast<std::size_t>(ix + iy * 0x9E3779B1ull + iz * 0x85EBCA77C2B2AE63ull) & mask_;
    while (true) {
      if (keys_[h] == key) {
        created = false;
        return slots_[h];
      }
      if (keys_[h] == kEmpty) {
        keys_[h] = key;
        slots_[h] = next;
        created = true;
        return next;
      }
      h = (h + 1) & mask_;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> slots_;
  std::size_t mask_ = 0;
};

/// Re-bins cells at a voxel size into @p out, combining sums exactly; @p parent (when given) receives
/// the index in @p out of each cell of @p in.
void rebin(const std::vector<CellSums>& in, double size, VoxelTable& table, std::vector<CellSums>& out,
           std::vector<std::uint32_t>* parent = nullptr) {
  table.reset(in.size());
  out.clear();
  if (parent) parent->resize(in.size());
  const double inv = 1.0 / size;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const CellSums& c = in[i];
    bool created = false;
    const std::uint32_t idx =
        table.find_or_insert(voxel_key(c.mean(), inv), static_cast<std::uint32_t>(out.size()), created);
    if (created) out.emplace_back();
    out[idx].add(c);
    if (parent) (*parent)[i] = idx;
  }
}

void to_soa(const std::vector<CellSums>& cells, const Eigen::Vector3d& origin, double size, PointCells& out) {
  out.origin = origin;
  out.voxel_size = size;
  for (auto* v :
       {&out.n, &out.mx, &out.my, &out.mz, &out.sxx, &out.sxy, &out.sxz, &out.syy, &out.syz, &out.szz}) {
    v->resize(cells.size());
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const CellSums& c = cells[i];
    const Eigen::Vector3d m = c.mean();
    const double inv = 1.0 / c.n;
    out.n[i] = static_cast<float>(c.n);
    out.mx[i] = static_cast<float>(m.x()), out.my[i] = static_cast<float>(m.y()),
    out.mz[i] = static_cast<float>(m.z());
    // Within-cell covariance; clamp the tiny negative diagonals that rounding can leave.
    out.sxx[i] = static_cast<float>(std::max(0.0, c.ss[0] * inv - m.x() * m.x()));
    out.sxy[i] = static_cast<float>(c.ss[1] * inv - m.x() * m.y());
    out.sxz[i] = static_cast<float>(c.ss[2] * inv - m.x() * m.z());
    out.syy[i] = static_cast<float>(std::max(0.0, c.ss[3] * inv - m.y() * m.y()));
    out.syz[i] = static_cast<float>(c.ss[4] * inv - m.y() * m.z());
    out.szz[i] = static_cast<float>(std::max(0.0, c.ss[5] * inv - m.z() * m.z()));
  }
}

}  // namespace

double PointCells::total_points() const {
  return std::accumulate(n.begin(), n.end(), 0.0);
}

constexpr double kMinVoxel = 0.002;  ///< metres: below this a voxel holds one depth sample anyway

struct CellAggregator::Storage {
  VoxelTable table;
  std::vector<CellSums> cells, spare;
  PointCells out, coarse;
  double start_size = 0.03;  ///< first-pass voxel size (fixed: the result depends on the input alone)
};

namespace {

/// One pass from the points into cells of @p size. Consecutive points of a depth image usually share a
/// voxel, so the last key is checked before the hash table.
void bin_points(const sensors::PointCloud& points, const Eigen::Vector3d& origin, double size,
                CellAggregator::Storage& st) {
  st.cells.clear();
  st.table.reset(points.size());
  const double inv = 1.0 / size;
  std::uint64_t last_key = ~0ull;
  std::uint32_t last_idx = 0;
  for (const auto& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>() - origin;
    const std::uint64_t key = voxel_key(p, inv);
    if (key != last_key) {
      bool created = false;
      last_idx = st.table.find_or_insert(key, static_cast<std::uint32_t>(st.cells.size()), created);
      if (created) st.cells.emplace_back();
      last_key = key;
    }
    st.cells[last_idx].add_point(p.x(), p.y(), p.z());
  }
}

}  // namespace

CellAggregator::CellAggregator() : storage_(std::make_unique<Storage>()) {}
CellAggregator::~CellAggregator() = default;
CellAggregator::CellAggregator(CellAggregator&&) noexcept = default;
CellAggregator& CellAggregator::operator=(CellAggregator&&) noexcept = default;

const PointCells& CellAggregator::aggregate(const sensors::PointCloud& points, std::size_t target_cells) {
  Storage& st = *storage_;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& p : points) origin += p.cast<double>();
  if (!points.empty()) origin /= static_cast<double>(points.size());
  st.cells.clear();
  if (target_cells == 0 || points.size() <= target_cells) {
    st.cells.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d p = points[i].cast<double>() - origin;
      st.cells[i] = CellSums{};
      st.cells[i].add_point(p.x(), p.y(), p.z());
    }
    to_soa(st.cells, origin, 0.0, st.out);
    return st.out;
  }
  // First pass straight from the points at a fixed voxel size, then coarsen the cells (cells on a
  // surface scale as 1 / size^2) until near the target, or start again finer when the first pass was
  // already too coarse. Nothing carries over between calls, so equal inputs give equal cells.
  double size = st.start_size;
  for (int attempt = 0; attempt < 4; ++attempt) {
    bin_points(points, origin, size, st);
    if (st.cells.size() * 3 >= target_cells * 2 || size <= kMinVoxel) break;
    size = std::max(
        kMinVoxel,
        size * 0.8 * std::sqrt(static_cast<double>(st.cells.size()) / static_cast<double>(target_cells)));
  }
  for (int pass = 0; pass < 8 && st.cells.size() > target_cells * 3 / 2; ++pass) {
    size *= std::clamp(std::sqrt(static_cast<double>(st.cells.size()) / static_cast<double>(target_cells)),
                       1.15, 4.0);
    rebin(st.cells, size, st.table, st.spare);
    st.cells.swap(st.spare);
  }
  to_soa(st.cells, origin, size, st.out);
  return st.out;
}

const PointCells& CellAggregator::coarsen(std::size_t target_cells, std::vector<std::uint32_t>& parent) {
  Storage& st = *storage_;
  const PointCells& fine = st.out;
  if (fine.voxel_size <= 0.0 || target_cells == 0 || target_cells >= fine.size()) {
    parent.resize(fine.size());
    std::iota(parent.begin(), parent.end(), 0u);
    st.coarse = fine;
    return st.coarse;
  }
  // Cells on a surface scale as 1 / size^2; one re-bin of the fine sums (exact), no second pass over points.
  const double factor =
      std::clamp(std::sqrt(static_cast<double>(fine.size()) / static_cast<double>(target_cells)), 1.0, 8.0);
  const double size = fine.voxel_size * factor;
  rebin(st.cells, size, st.table, st.spare, &parent);
  to_soa(st.spare, fine.origin, size, st.coarse);
  return st.coarse;
}

PointCells aggregate_points(const sensors::PointCloud& points, std::size_t target_cells) {
  CellAggregator aggregator;
  return aggregator.aggregate(points, target_cells);
}

}  // namespace speleo::gmm::detail
