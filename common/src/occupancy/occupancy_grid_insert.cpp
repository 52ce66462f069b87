// OccupancyGrid's ray insertion: OctoMap's insertPointCloud batch semantics (see occupancy_grid.hpp).
//
// A batch marks cells in batch_mark_ (kFree for traversed cells, then kHit for end cells, so a hit wins)
// and in the box [box_lo_, box_hi_] that holds them; commit_batch scans the box and applies one update per
// marked cell. Rays from an origin inside the window whose end lies in the window (with a cell to spare)
// are staged (four points at a time by detail::stage_simple_points while they are all simple, else one by
// one), set up by detail::prepare_rays and walked by detail::walk_rays in order of length, kStage at a time;
// other rays are traced one by one with clipping to the window.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "speleo/occupancy/detail/log_odds_update.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::occupancy {
namespace {

bool finite(const Eigen::Vector3f& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

/// @p v when @p keep, else +0.0, without a branch.
inline double masked(double v, bool keep) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) &
                               (std::uint64_t{0} - static_cast<std::uint64_t>(keep)));
}

/// Whether every key of @p p lies within +-kMaxLatticeKey.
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

void OccupancyGrid::extend_box(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  box_lo_ = {std::min(box_lo_[0], x), std::min(box_lo_[1], y), std::min(box_lo_[2], z)};
  box_hi_ = {std::max(box_hi_[0], x), std::max(box_hi_[1], y), std::max(box_hi_[2], z)};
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
    ++(hit ? stats.occupied_updates : stats.free_updates);
    const float v = detail::updated_log_odds(before, hit, hit_, miss_, clamp_min_, clamp_max_);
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

void OccupancyGrid::insert_from_outside(const Eigen::Vector3f& origin,
                                        std::span<const Eigen::Vector3f> points, const InsertOptions& options,
                                        InsertStats& stats) {
  const bool limited = options.max_range >= 0.0;
  const float max_range_f = static_cast<float>(options.max_range);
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
      trace_clipped(origin, p);
      if (const auto idx = index_of_key(lattice_.key(p))) {
        batch_hits_.push_back(*idx);
        const auto c = cell(*idx);
        extend_box(c[0], c[1], c[2]);
      }
    } else {
      // octomap: direction = (p - origin).normalized(); new_end = origin + direction * (float) maxrange.
      const float inv = static_cast<float>(range);
      const Eigen::Vector3f new_end(origin.x() + (dx / inv) * max_range_f,
                                    origin.y() + (dy / inv) * max_range_f,
                                    origin.z() + (dz / inv) * max_range_f);
      ++stats.rays_truncated;
      if (in_key_range(lattice_, new_end)) trace_clipped(origin, new_end);
    }
  }
}

detail::OriginTerms OccupancyGrid::origin_terms(const Eigen::Vector3f& origin, std::uint32_t ol[3]) const {
  // border = voxel centre + (float)(step * resolution / 2), as detail::setup_ray.
  detail::OriginTerms o;
  const double half = static_cast<float>(lattice_.resolution() * 0.5);
  for (int i = 0; i < 3; ++i) {
    const std::int32_t k = lattice_.key(origin[i], i);
    ol[i] = static_cast<std::uint32_t>(k) - static_cast<std::uint32_t>(offset_[i]);
    const double centre = lattice_.centre(k, i);
    o.up[i] = (centre + half) - static_cast<double>(origin[i]);
    o.down[i] = (centre + -half) - static_cast<double>(origin[i]);
  }
  o.stride[0] = 1;
  o.stride[1] = dims_[0];
  o.stride[2] = static_cast<std::int64_t>(dims_[0]) * dims_[1];
  o.resolution = lattice_.resolution();
  o.index = index(ol[0], ol[1], ol[2]);
  return o;
}

void OccupancyGrid::walk_staged(const detail::OriginTerms& origin) {
  if (staged_ == 0) return;
  const std::size_t n = staged_;
  prepared_.resize(n);
  const detail::StagedRays rays = {
      {stage_d_.data(), stage_d_.data() + kStage, stage_d_.data() + 2 * kStage}, stage_end_.data(), n};
  detail::prepare_rays(origin, rays, prepared_.data(), kernel_);
  detail::order_by_steps(std::span<const std::uint32_t>(stage_steps_.data(), n), walk_order_);
  detail::walk_rays(prepared_, walk_order_, batch_mark_.data(), static_cast<std::uint32_t>(values_.size()),
                    kFree, kernel_);
  staged_ = 0;
}

void OccupancyGrid::stage_point(const Eigen::Vector3f& p, InsideBatch& batch, InsertStats& stats) {
  const Eigen::Vector3f& origin = batch.origin;
  std::int32_t k[3];
  if (!finite(p) || !keys_in_range(p, k)) {
    ++stats.rays_rejected;
    return;
  }
  ++stats.rays;
  Eigen::Vector3f end = p;
  bool hit = true;
  float d[3] = {p.x() - origin.x(), p.y() - origin.y(), p.z() - origin.z()};
  if (batch.max_range >= 0.0) {
    // octomap::Vector3::norm: the float sum of squares, then sqrt in double.
    const double range = std::sqrt(static_cast<double>(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    if (range > batch.max_range) {
      // octomap: direction = (p - origin).normalized(); new_end = origin + direction * (float) maxrange.
      const float r = static_cast<float>(range), m = static_cast<float>(batch.max_range);
      end = Eigen::Vector3f(origin.x() + (d[0] / r) * m, origin.y() + (d[1] / r) * m,
                            origin.z() + (d[2] / r) * m);
      ++stats.rays_truncated;
      if (!keys_in_range(end, k)) return;
      hit = false;
      for (int i = 0; i < 3; ++i) d[i] = end[i] - origin[i];
    }
  }
  std::uint32_t e[3];
  bool fast = true;
  for (int i = 0; i < 3; ++i) {
    // Keys are within +-2^30 and so is the offset: unsigned differences are exact modulo 2^32.
    e[i] = static_cast<std::uint32_t>(k[i]) - static_cast<std::uint32_t>(offset_[i]);
    fast = fast && dims_[i] >= 3 && e[i] - 1u < dims_[i] - 2u;  // 1 <= e <= dims - 2: its 3x3x3 inside
  }
  if (!fast) {
    if (hit && e[0] < dims_[0] && e[1] < dims_[1] && e[2] < dims_[2]) {
      batch_hits_.push_back(index(e[0], e[1], e[2]));
      extend_box(e[0], e[1], e[2]);
    }
    trace_clipped(origin, end);
    return;
  }
  for (int i = 0; i < 3; ++i) {
    batch.lo[i] = std::min(batch.lo[i], e[i]);
    batch.hi[i] = std::max(batch.hi[i], e[i]);
  }
  const std::uint32_t end_index = index(e[0], e[1], e[2]);
  if (hit) batch_hits_.push_back(end_index);
  const auto distance = [](std::uint32_t a, std::uint32_t b) { return a > b ? a - b : b - a; };
  const std::uint32_t* ol = batch.origin_cell;
  const std::uint32_t steps = distance(e[0], ol[0]) + distance(e[1], ol[1]) + distance(e[2], ol[2]);
  if (steps == 0) return;  // one voxel: nothing traversed
  for (int i = 0; i < 3; ++i) stage_d_[i * kStage + staged_] = d[i];
  stage_end_[staged_] = end_index;
  stage_steps_[staged_] = steps;
  if (++staged_ == kStage) walk_staged(batch.terms);  // keep the batch's rays in cache
}

std::size_t OccupancyGrid::stage_simple(const Eigen::Vector3f* points, std::size_t count, InsideBatch& batch,
                                        InsertStats& stats) {
  const std::size_t room = std::min(count, kStage - staged_);
  const std::size_t hits = batch_hits_.size();
  batch_hits_.resize(hits + room);
  detail::StageTarget target = {
      {stage_d_.data() + staged_, stage_d_.data() + kStage + staged_, stage_d_.data() + 2 * kStage + staged_},
      stage_end_.data() + staged_,
      stage_steps_.data() + staged_,
      batch_hits_.data() + hits,
      {batch.lo[0], batch.lo[1], batch.lo[2]},
      {batch.hi[0], batch.hi[1], batch.hi[2]}};
  const std::size_t n = detail::stage_simple_points(batch.geometry, points->data(), room, target, kernel_);
  batch_hits_.resize(hits + n);
  for (int i = 0; i < 3; ++i) batch.lo[i] = target.lo[i], batch.hi[i] = target.hi[i];
  stats.rays += n;
  staged_ += n;
  if (staged_ == kStage) walk_staged(batch.terms);
  return n;
}

void OccupancyGrid::insert_from_inside(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points,
                                       const InsertOptions& options, InsertStats& stats) {
  InsideBatch batch;
  batch.origin = origin;
  batch.max_range = options.max_range;
  batch.terms = origin_terms(origin, batch.origin_cell);
  batch.lo = dims_;
  detail::StageGeometry& g = batch.geometry;
  bool simple = options.max_range < 0.0;
  for (int i = 0; i < 3; ++i) {
    g.anchor[i] = lattice_.anchor()[i];
    g.offset[i] = static_cast<std::uint32_t>(offset_[i]);
    g.dims[i] = dims_[i];
    g.origin_cell[i] = batch.origin_cell[i];
    g.origin[i] = origin[i];
    simple = simple && dims_[i] >= 3;
  }
  g.inverse_resolution = lattice_.inverse_resolution();
  // Runs of simple points four at a time (stage_simple); the four that end a run one by one (stage_point).
  for (std::size_t i = 0; i < points.size();) {
    if (simple) i += stage_simple(points.data() + i, points.size() - i, batch, stats);
    for (const std::size_t stop = std::min(points.size(), i + 4); i < stop; ++i)
      stage_point(points[i], batch, stats);
  }
  walk_staged(batch.terms);
  if (batch.lo[0] <= batch.hi[0]) {
    const std::uint32_t* ol = batch.origin_cell;
    extend_box(ol[0], ol[1], ol[2]);
    extend_box(batch.lo[0] - 1, batch.lo[1] - 1, batch.lo[2] - 1);
    extend_box(batch.hi[0] + 1, batch.hi[1] + 1, batch.hi[2] + 1);
  }
}

bool OccupancyGrid::keys_in_range(const Eigen::Vector3f& p, std::int32_t key[3]) const {
  // As in_key_range and Lattice::key, with floor taken exactly by truncation once |v| < 2^31.
  const Eigen::Vector3d& anchor = lattice_.anchor();
  for (int i = 0; i < 3; ++i) {
    const double v = lattice_.inverse_resolution() * (static_cast<double>(p[i]) - anchor[i]);
    if (!(std::fabs(v) < 2147483648.0)) return false;
    const auto t = static_cast<std::int64_t>(v);
    const std::int64_t f = t - (static_cast<double>(t) > v ? 1 : 0);
    if (f > static_cast<std::int64_t>(kMaxLatticeKey) || f < -static_cast<std::int64_t>(kMaxLatticeKey))
      return false;
    key[i] = static_cast<std::int32_t>(f);
  }
  return true;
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
  batch_hits_.clear();
  if (origin_inside) {
    insert_from_inside(origin, points, options, stats);
  } else {
    insert_from_outside(origin, points, options, stats);
  }
  // An end voxel is occupied even where another ray of the batch passed through it.
  for (std::uint32_t idx : batch_hits_) batch_mark_[idx] = kHit;
  commit_batch(stats);
  return stats;
}

}  // namespace speleo::occupancy
