#include "speleo/planning/information_reward.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace speleo::planning {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("planning: " + field + " " + why);
}

/// Entry and exit distances of origin + t dir, t in [0, length], through the box; false when it misses.
bool clip(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double length, const Eigen::Vector3d& lo,
          const Eigen::Vector3d& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = length;
  for (int i = 0; i < 3; ++i) {
    if (dir[i] == 0.0) {
      if (o[i] < lo[i] || o[i] >= hi[i]) return false;
      continue;
    }
    double a = (lo[i] - o[i]) / dir[i], b = (hi[i] - o[i]) / dir[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 < t1;
}

}  // namespace

void DepthSensorModel::validate() const {
  intrinsics.validate();
  if (beam_stride < 1) bad("beam_stride", "must be >= 1");
  if (beam_stride > std::min(intrinsics.width, intrinsics.height))
    bad("beam_stride", "exceeds the image size");
  if (!(std::isfinite(max_range) && max_range > 0.0)) bad("max_range", "must be finite and > 0");
  if (!body_from_optical.allFinite() ||
      !(body_from_optical * body_from_optical.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      body_from_optical.determinant() < 0.0) {
    bad("body_from_optical", "must be a rotation");
  }
}

std::vector<Eigen::Vector3d> DepthSensorModel::beam_directions() const {
  const sensors::PinholeCamera camera(intrinsics);
  std::vector<Eigen::Vector3d> out;
  const double half = 0.5 * beam_stride;
  for (double v = half; v < intrinsics.height; v += beam_stride) {
    for (double u = half; u < intrinsics.width; u += beam_stride) out.push_back(camera.ray_direction(u, v));
  }
  return out;
}

void InformationOptions::validate() const {
  if (!(std::isfinite(sigma) && sigma > 0.0)) bad("sigma", "must be finite and > 0");
  if (!std::isfinite(truncation_sigmas)) bad("truncation_sigmas", "must be finite");
  if (!(redundant_fraction >= 0.0) || !std::isfinite(redundant_fraction)) {
    bad("redundant_fraction", "must be finite and >= 0");
  }
  if (!(std::isfinite(view_dt) && view_dt > 0.0)) bad("view_dt", "must be finite and > 0");
}

void CountedCells::clear() {
  if (++generation_ == 0) {  // wrapped: start the stamps afresh
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    generation_ = 1;
  }
}

InformationReward::InformationReward(const occupancy::OccupancyGrid& grid, const DepthSensorModel& sensor,
                                     const InformationOptions& options)
    : grid_(&grid),
      sensor_(sensor),
      options_(options),
      csqmi_((options.validate(), options.sigma), options.truncation_sigmas) {
  sensor_.validate();
  directions_ = sensor_.beam_directions();
  table_lo_ = grid.clamp_min_log_odds();
  table_hi_ = grid.clamp_max_log_odds();
  const auto size = static_cast<std::size_t>(std::ceil((table_hi_ - table_lo_) * table_scale_)) + 2;
  table_.resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    table_[k] =
        1.0 / (1.0 + std::exp(-(static_cast<double>(table_lo_) + static_cast<double>(k) / table_scale_)));
  }
}

double InformationReward::probability_of(float l) const {
  if (options_.clamped_cells_known && l <= table_lo_) return 0.0;
  if (options_.clamped_cells_known && l >= table_hi_) return 1.0;
  if (l == 0.0f) return 0.5;
  if (!(l > table_lo_ && l < table_hi_)) return 1.0 / (1.0 + std::exp(-static_cast<double>(l)));
  const double x = (static_cast<double>(l) - static_cast<double>(table_lo_)) * table_scale_;
  const auto k = static_cast<std::size_t>(x);
  const double f = x - static_cast<double>(k);
  return table_[k] + f * (table_[k + 1] - table_[k]);
}

double InformationReward::trace(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  p_.clear();
  d_.clear();
  idx_.clear();
  double t0 = 0.0, t1 = 0.0;
  if (!clip(origin, dir, sensor_.max_range, grid_->origin(), grid_->max_corner(), t0, t1)) return 0.0;
  const occupancy::Lattice& lattice = grid_->lattice();
  const double res = lattice.resolution();
  occupancy::VoxelKey key = lattice.key(Eigen::Vector3d(origin + (t0 + 1e-9) * dir));
  double t_max[3], t_delta[3];
  int step[3];
  for (int i = 0; i < 3; ++i) {
    step[i] = dir[i] > 0.0 ? 1 : (dir[i] < 0.0 ? -1 : 0);
    if (step[i] == 0) {
      t_max[i] = t_delta[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    const double boundary = lattice.corner(key)[i] + (step[i] > 0 ? res : 0.0);
    t_max[i] = (boundary - origin[i]) / dir[i];
    t_delta[i] = res / std::abs(dir[i]);
  }
  // Walk cell coordinates and the linear index together (the segment lies in the window, up to rounding).
  const std::span<const float> values = grid_->values();
  const occupancy::GridDims& dims = grid_->dims();
  const std::int64_t stride[3] = {1, static_cast<std::int64_t>(dims[0]),
                                  static_cast<std::int64_t>(dims[0]) * static_cast<std::int64_t>(dims[1])};
  occupancy::VoxelKey cell = key - grid_->offset();
  const auto inside = [&](int axis) {
    return cell[axis] >= 0 && cell[axis] < static_cast<std::int32_t>(dims[axis]);
  };
  if (!inside(0) || !inside(1) || !inside(2)) return t1;
  std::int64_t index = cell.x() + stride[1] * cell.y() + stride[2] * cell.z();
  double t_in = t0;
  while (t_in < t1) {
    const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    const double t_out = std::min(t_max[axis], t1);
    const double p = probability_of(values[static_cast<std::size_t>(index)]);
    p_.push_back(p);
    d_.push_back(0.5 * (t_in + t_out));
    idx_.push_back(static_cast<std::uint32_t>(index));
    if (p >= 1.0) break;  // a certain hit: nothing beyond matters
    t_in = t_out;
    cell[axis] += step[axis];
    if (!inside(axis)) break;  // rounding at the window's edge
    index += step[axis] * stride[axis];
    t_max[axis] += t_delta[axis];
  }
  return t1;
}

BeamCells InformationReward::beam_cells(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                        std::vector<std::uint32_t>* indices) const {
  BeamCells b;
  b.end_distance = trace(origin, direction);
  b.distance = d_;
  b.probability = p_;
  if (indices) *indices = idx_;
  return b;
}

double InformationReward::beam(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  const double length = trace(origin, direction);
  ++stats_.beams_evaluated;
  stats_.cells += p_.size();
  if (p_.empty()) return 0.0;
  return csqmi_.evaluate(p_, d_, length);
}

double InformationReward::at_pose(const geometry::Pose& body, CountedCells& counted,
                                  std::vector<std::uint32_t>* newly) {
  const Eigen::Matrix3d r = body.rotation() * sensor_.body_from_optical;
  const Eigen::Vector3d& origin = body.translation();
  double total = 0.0;
  for (const Eigen::Vector3d& d_optical : directions_) {
    const Eigen::Vector3d dir = r * d_optical;
    const double length = trace(origin, dir);
    std::size_t uncertain = 0, seen = 0;
    fresh_.clear();  // uncertain cells not counted yet
    for (std::size_t i = 0; i < p_.size(); ++i) {
      if (p_[i] > 0.0 && p_[i] < 1.0) {
        ++uncertain;
        if (counted.contains(idx_[i])) {
          ++seen;
        } else {
          fresh_.push_back(idx_[i]);
        }
      }
    }
    if (uncertain == 0) continue;  // every cell certain: exactly zero information
    if (static_cast<double>(seen) >= options_.redundant_fraction * static_cast<double>(uncertain)) {
      ++stats_.beams_skipped;
      continue;
    }
    ++stats_.beams_evaluated;
    stats_.cells += p_.size();
    total += csqmi_.evaluate(p_, d_, length);
    for (std::uint32_t i : fresh_) counted.insert(i);  // a beam crosses each voxel once
    if (newly) newly->insert(newly->end(), fresh_.begin(), fresh_.end());
  }
  return total;
}

std::vector<geometry::Pose> InformationReward::view_poses(const MotionPrimitive& primitive) const {
  std::vector<geometry::Pose> out;
  const double t_end = primitive.duration();
  for (double t = options_.view_dt; t < t_end - 1e-9; t += options_.view_dt) {
    out.push_back(primitive.state_at(t).body_pose());
  }
  out.push_back(primitive.end().body_pose());
  return out;
}

double InformationReward::along(const MotionPrimitive& primitive, CountedCells& counted,
                                std::vector<std::uint32_t>* newly) {
  double total = 0.0;
  for (const geometry::Pose& pose : view_poses(primitive)) total += at_pose(pose, counted, newly);
  return total;
}

}  // namespace speleo::planning
