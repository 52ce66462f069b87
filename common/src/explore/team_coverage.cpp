#include "speleo/explore/team_coverage.hpp"

#include "speleo/explore/observed_voxels.hpp"

#include <stdexcept>

namespace speleo::explore {

TeamCoverage::TeamCoverage(sim::VoxelGrid truth) : truth_(std::move(truth)), seen_(truth_.cells.size(), 0) {
  if (truth_.cells.empty() || !(truth_.resolution_m > 0.0)) {
    throw std::invalid_argument("coverage: empty ground-truth grid");
  }
  for (sim::VoxelState s : truth_.cells) targets_ += s != sim::VoxelState::outside ? 1 : 0;
  if (targets_ == 0) throw std::invalid_argument("coverage: the ground truth has no free or occupied voxel");
}

void TeamCoverage::mark(std::size_t index) {
  if (seen_[index] != 0) return;
  seen_[index] = 1;
  if (truth_.cells[index] != sim::VoxelState::outside) {
    ++observed_;
    ++fresh_;
  }
}

std::size_t TeamCoverage::add_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& end) {
  fresh_ = 0;
  for_each_segment_voxel(CoverageLattice::of(truth_), origin, end,
                         [this](std::size_t index) { mark(index); });
  return fresh_;
}

std::size_t TeamCoverage::add_scan(const Eigen::Vector3d& origin, std::span<const Eigen::Vector3f> points) {
  std::size_t fresh = 0;
  for (const Eigen::Vector3f& q : points) fresh += add_ray(origin, q.cast<double>());
  return fresh;
}

}  // namespace speleo::explore
