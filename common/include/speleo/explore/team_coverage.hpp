#pragma once
/// @file team_coverage.hpp
/// @brief Coverage for the exploration harness: the fraction of the cave's ground-truth voxels (free and
/// occupied, speleo/sim/ground_truth.hpp) that some robot of the team has observed with its own sensor.
///
/// A voxel is observed when a sensor ray passes through it or ends in it: every voxel of the ground-truth
/// grid that the segment from the sensor to a measured point touches (Amanatides–Woo traversal of the
/// segment clipped to the grid, the point's own voxel included: for_each_segment_voxel, observed_voxels.hpp).
/// Only `free` and `occupied` voxels count, in the numerator and the denominator; `outside` voxels (rock,
/// open air) are ignored.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/ground_truth.hpp"

namespace speleo::explore {

class TeamCoverage {
 public:
  /// @throws std::invalid_argument when the grid is empty or has no free or occupied voxel.
  explicit TeamCoverage(sim::VoxelGrid truth);

  /// Marks the voxels the segment from @p origin to @p end touches; returns how many target voxels
  /// were observed for the first time.
  std::size_t add_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& end);
  /// add_ray for every point of a scan from @p origin.
  std::size_t add_scan(const Eigen::Vector3d& origin, std::span<const Eigen::Vector3f> points);

  /// Observed target voxels / target voxels, 0..1.
  [[nodiscard]] double coverage() const {
    return static_cast<double>(observed_) / static_cast<double>(targets_);
  }
  [[nodiscard]] std::size_t observed() const { return observed_; }
  [[nodiscard]] std::size_t targets() const { return targets_; }
  [[nodiscard]] const sim::VoxelGrid& truth() const { return truth_; }
  [[nodiscard]] bool seen(std::size_t index) const { return seen_[index] != 0; }

 private:
  void mark(std::size_t index);

  sim::VoxelGrid truth_;
  std::vector<std::uint8_t> seen_;
  std::size_t targets_ = 0;
  std::size_t observed_ = 0;
  std::size_t fresh_ = 0;
};

}  // namespace speleo::explore
