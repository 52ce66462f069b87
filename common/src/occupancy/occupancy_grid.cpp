#include "speleo/occupancy/occupancy_grid.hpp"

#include <algorithm>
#include <bit>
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

bool finite(const Eigen::Vector3f& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

void check_probability(double p, const char* field) {
  if (!(p > 0.0 && p < 1.0)) bad(field, "must lie in (0, 1), got " + std::to_string(p));
}

/// Whether every key of @p p lies within +-kMaxLatticeKey.
/// @p v when @p keep, else +0.0, without a branch.
inline double masked(double v, bool keep) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) &
                               (std::uint64_t{0} - static_cast<std::uint64_t>(keep)));
}

bool in_key_range(const Lattice& lattice, const Eigen::Vector3f& p) {
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(lattice.key_value(p[i], i)) > kMaxLatticeKey) return false;
  }
  return true;
}

/// Entry and exit distances of the segment origin + t * dir, t in [0, length], through the box; false when
/// it misses.
bool clip_to_box(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double length,
                 const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max, double& t_enter,
                 double& t_exit) {
  t_enter = 0.0;
  t_exit = length;
  for (int i = 0; i < 3; ++i) {
    if (dir[i] == 0.0) {
      if (origin[i] < box_min[i] || origin[i] > box_max[i]) return false;
      continue;
    }
    double t0 = (box_min[i] - origin[i]) / dir[i];
    double t1 = (box_max[i] - origin[i]) / dir[i];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return false;
  }
  return true;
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

void OccupancyGrid::extend_box(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  box_lo_ = {std::min(box_lo_[0], x), std::min(box_lo_[1], y), std::min(box_lo_[2], z)};
  box_hi_ = {std::max(box_hi_[0], x), std::max(box_hi_[1], y), std::max(box_hi_[2], z)};
}

void OccupancyGrid::add_ray(const Eigen::Vector3f& origin, const Eigen::Vector3f& end, bool origin_inside) {
  if (origin_inside) {
    std::uint32_t e[3];
    bool fast = true;
    for (int i = 0; i < 3; ++i) {
      // Keys are within +-2^30 and so is the offset: unsigned differences are exact modulo 2^32.
      e[i] = static_cast<std::uint32_t>(lattice_.key(end[i], i)) - static_cast<std::uint32_t>(offset_[i]);
      fast = fast && dims_[i] >= 3 && e[i] - 1u < dims_[i] - 2u;  // 1 <= e <= dims - 2: its 3x3x3 is inside
    }
    if (fast) {
      detail::RayState s;
      if (!detail::setup_ray(lattice_, origin, end, TraversalWindow{}, s)) return;  // one voxel: no free
      detail::PreparedRay r;
      std::uint32_t o[3];
      const double stride[3] = {1.0, static_cast<double>(dims_[0]),
                                static_cast<double>(dims_[0]) * static_cast<double>(dims_[1])};
      for (int i = 0; i < 3; ++i) {
        o[i] = static_cast<std::uint32_t>(s.key[i]) - static_cast<std::uint32_t>(offset_[i]);
        r.t_max[i] = s.t_max[i];
        r.t_delta[i] = s.t_delta[i];
        r.index_step[i] = s.step[i] * stride[i];
      }
      r.index = static_cast<double>(index(o[0], o[1], o[2]));
      r.end_index = static_cast<double>(index(e[0], e[1], e[2]));
      r.length = s.length;
      extend_box(o[0], o[1], o[2]);
      extend_box(e[0] - 1, e[1] - 1, e[2] - 1);
      extend_box(e[0] + 1, e[1] + 1, e[2] + 1);
      prepared_.push_back(r);
      if (prepared_.size() >= 512) walk_prepared();  // keep the batch's rays in cache
      return;
    }
  }
  trace_clipped(origin, end);
}

void OccupancyGrid::walk_prepared() {
  detail::walk_rays(prepared_, batch_mark_.data(), static_cast<std::uint32_t>(values_.size()), kFree,
                    kernel_);
  prepared_.clear();
}

void OccupancyGrid::trace_clipped(const Eigen::Vector3f& origin, const Eigen::Vector3f& end) {
  const std::uint32_t off[3] = {static_cast<std::uint32_t>(offset_[0]),
                                static_cast<std::uint32_t>(offset_[1]),
                                static_cast<std::uint32_t>(offset_[2])};
  const std::uint32_t d0 = dims_[0], d1 = dims_[1], d2 = dims_[2];
  std::uint8_t* mark = batch_mark_.data();

  // Keys are within +-2^30 and so is the offset: unsigned differences are exact modulo 2^32.
  const auto local = [&](std::int32_t k, int axis) { return static_cast<std::uint32_t>(k) - off[axis]; };
  bool inside = true;
  for (int i = 0; i < 3; ++i) inside = inside && local(lattice_.key(origin[i], i), i) < dims_[i];

  TraversalWindow window;
  if (!inside) {
    const Eigen::Vector3d o = origin.cast<double>();
    Eigen::Vector3d dir = end.cast<double>() - o;
    const double length = dir.norm();
    double t_enter = 0.0, t_exit = 0.0;
    if (length == 0.0 || !clip_to_box(o, dir / length, length, box_min_, box_max_, t_enter, t_exit)) return;
    const double margin = 2.0 * lattice_.resolution();
    // Walk the first stretch outside exactly (bit-identical to an unclipped walk); jump far ones.
    if (t_enter > 64.0 * lattice_.resolution()) window.skip_to = t_enter - margin;
    window.stop_after = t_exit + margin;
  }
  detail::RayState ray;
  if (!detail::setup_ray(lattice_, origin, end, window, ray)) return;
  // computeRayKeys' incremental phase on local cell coordinates (unsigned, modulo 2^32: a coordinate is in
  // the window iff < dims), written without data-dependent branches in the axis choice. Tie-breaking,
  // accumulation (t_max += t_delta) and both stopping rules are OctoMap's.
  std::uint32_t l0 = local(ray.key[0], 0), l1 = local(ray.key[1], 1), l2 = local(ray.key[2], 2);
  const std::uint32_t e0 = local(ray.end_key[0], 0), e1 = local(ray.end_key[1], 1),
                      e2 = local(ray.end_key[2], 2);
  const std::uint32_t st0 = static_cast<std::uint32_t>(ray.step[0]),
                      st1 = static_cast<std::uint32_t>(ray.step[1]),
                      st2 = static_cast<std::uint32_t>(ray.step[2]);
  const std::uint32_t di0 = st0, di1 = st1 * d0, di2 = st2 * d0 * d1;
  std::uint32_t idx = l0 + d0 * (l1 + d1 * l2);
  double t0 = ray.t_max[0], t1 = ray.t_max[1], t2 = ray.t_max[2];
  const double dt0 = ray.t_delta[0], dt1 = ray.t_delta[1], dt2 = ray.t_delta[2];
  const double length = ray.length;
  const double stop_after = window.stop_after;
  // Each key moves monotonically, so the visited cells lie in the box of the first and the last one.
  bool entered = false;
  std::uint32_t first[3] = {0, 0, 0}, last[3] = {0, 0, 0};
  const auto visit = [&]() {
    if (!entered) {
      entered = true;
      first[0] = l0, first[1] = l1, first[2] = l2;
    }
    last[0] = l0, last[1] = l1, last[2] = l2;
    mark[idx] = kFree;
  };
  if (l0 < d0 && l1 < d1 && l2 < d2) visit();
  while (true) {
    const bool c01 = t0 < t1, c02 = t0 < t2, c12 = t1 < t2;
    const bool s0 = c01 && c02;
    const bool s1 = !c01 && c12;
    const bool s2 = !(s0 || s1);
    const double t_entry = s0 ? t0 : (s1 ? t1 : t2);
    // t += s ? dt : 0, as masks (t + 0.0 == t exactly).
    t0 += masked(dt0, s0);
    t1 += masked(dt1, s1);
    t2 += masked(dt2, s2);
    l0 += st0 & (0u - static_cast<std::uint32_t>(s0));
    l1 += st1 & (0u - static_cast<std::uint32_t>(s1));
    l2 += st2 & (0u - static_cast<std::uint32_t>(s2));
    idx += (di0 & (0u - static_cast<std::uint32_t>(s0))) | (di1 & (0u - static_cast<std::uint32_t>(s1))) |
           (di2 & (0u - static_cast<std::uint32_t>(s2)));
    if (((l0 ^ e0) | (l1 ^ e1) | (l2 ^ e2)) == 0) break;
    const double m01 = t0 < t1 ? t0 : t1;
    if ((m01 < t2 ? m01 : t2) > length) break;
    if (t_entry > stop_after) break;
    if (l0 < d0 && l1 < d1 && l2 < d2) {
      visit();
    } else if (entered) {
      break;  // the window is convex: once left, done
    }
  }
  if (entered) {
    extend_box(first[0], first[1], first[2]);
    extend_box(last[0], last[1], last[2]);
  }
}

void OccupancyGrid::commit_batch(InsertStats& stats) {
  std::uint8_t* mark = batch_mark_.data();
  float* values = values_.data();
  const auto update = [&](std::uint32_t idx) {
    const bool hit = mark[idx] == kHit;
    mark[idx] = kNone;
    const float before = values[idx];
    // octomap::OccupancyOcTreeBase::updateNode: early abort at the clamp, then add and clamp.
    if (hit) {
      ++stats.occupied_updates;
      if (before >= clamp_max_) return;
    } else {
      ++stats.free_updates;
      if (before <= clamp_min_) return;
    }
    float v = before + (hit ? hit_ : miss_);
    if (v < clamp_min_) {
      v = clamp_min_;
    } else if (v > clamp_max_) {
      v = clamp_max_;
    }
    if (v != before) {
      values[idx] = v;
      record(idx);
    }
  };
  // Every marked cell lies in the batch's box: scan its rows eight cells at a time.
  if (box_lo_[0] <= box_hi_[0]) {
    const std::uint32_t width = box_hi_[0] - box_lo_[0] + 1;
    for (std::uint32_t z = box_lo_[2]; z <= box_hi_[2]; ++z) {
      for (std::uint32_t y = box_lo_[1]; y <= box_hi_[1]; ++y) {
        const std::uint32_t row = index(box_lo_[0], y, z);
        std::uint32_t x = 0;
        for (; x + 8 <= width; x += 8) {
          std::uint64_t word;
          std::memcpy(&word, mark + row + x, sizeof word);
          if (word == 0) continue;
          for (std::uint32_t k = x; k < x + 8; ++k) {
            if (mark[row + k] != kNone) update(row + k);
          }
        }
        for (; x < width; ++x) {
          if (mark[row + x] != kNone) update(row + x);
        }
      }
    }
  }
  box_lo_ = dims_;
  box_hi_ = {0, 0, 0};
}

InsertStats OccupancyGrid::insert_ray(const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
                                      const InsertOptions& options) {
  return insert_points(origin, std::span<const Eigen::Vector3f>(&end, 1), options);
}

InsertStats OccupancyGrid::insert_points(const Eigen::Vector3f& origin,
                                         std::span<const Eigen::Vector3f> points,
                                         const InsertOptions& options) {
  options.validate();
  InsertStats stats;
  if (!finite(origin) || !in_key_range(lattice_, origin)) {
    stats.rays_rejected = points.size();
    return stats;
  }
  bool origin_inside = true;
  for (int i = 0; i < 3; ++i) {
    const std::uint32_t o =
        static_cast<std::uint32_t>(lattice_.key(origin[i], i)) - static_cast<std::uint32_t>(offset_[i]);
    origin_inside = origin_inside && o < dims_[i];
  }
  const bool limited = options.max_range >= 0.0;
  const float max_range_f = static_cast<float>(options.max_range);
  batch_hits_.clear();
  for (const Eigen::Vector3f& p : points) {
    if (!finite(p) || !in_key_range(lattice_, p)) {
      ++stats.rays_rejected;
      continue;
    }
    ++stats.rays;
    // octomap::Vector3::norm: the float sum of squares, then sqrt in double.
    const float dx = p.x() - origin.x(), dy = p.y() - origin.y(), dz = p.z() - origin.z();
    const double range = std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
    if (!limited || range <= options.max_range) {
      add_ray(origin, p, origin_inside);
      const std::uint32_t x = static_cast<std::uint32_t>(lattice_.key(p[0], 0)) -
                              static_cast<std::uint32_t>(offset_[0]),
                          y = static_cast<std::uint32_t>(lattice_.key(p[1], 1)) -
                              static_cast<std::uint32_t>(offset_[1]),
                          z = static_cast<std::uint32_t>(lattice_.key(p[2], 2)) -
                              static_cast<std::uint32_t>(offset_[2]);
      if (x < dims_[0] && y < dims_[1] && z < dims_[2]) {
        batch_hits_.push_back(index(x, y, z));
        extend_box(x, y, z);
      }
    } else {
      // octomap: direction = (p - origin).normalized(); new_end = origin + direction * (float) maxrange.
      const float inv = static_cast<float>(range);
      const Eigen::Vector3f new_end(origin.x() + (dx / inv) * max_range_f,
                                    origin.y() + (dy / inv) * max_range_f,
                                    origin.z() + (dz / inv) * max_range_f);
      ++stats.rays_truncated;
      if (in_key_range(lattice_, new_end)) add_ray(origin, new_end, origin_inside);
    }
  }
  walk_prepared();
  // An end voxel is occupied even where another ray of the batch passed through it.
  for (std::uint32_t idx : batch_hits_) batch_mark_[idx] = kHit;
  commit_batch(stats);
  return stats;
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
