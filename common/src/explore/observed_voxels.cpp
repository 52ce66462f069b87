#include "speleo/explore/observed_voxels.hpp"

#include <stdexcept>
#include <string>

namespace speleo::explore {

void CoverageLattice::validate() const {
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0))
    throw std::invalid_argument("coverage lattice: resolution must be finite and > 0");
  if (!origin.allFinite()) throw std::invalid_argument("coverage lattice: origin must be finite");
  if (size.minCoeff() < 1) throw std::invalid_argument("coverage lattice: size must be >= 1 per axis");
  if (static_cast<double>(size.x()) * size.y() * size.z() > 4294967295.0)
    throw std::invalid_argument("coverage lattice: more than 2^32 - 1 voxels");
}

ObservedVoxels::ObservedVoxels(const CoverageLattice& lattice) : lattice_(lattice) {
  lattice_.validate();
  seen_.assign(lattice_.cells(), 0);
}

std::size_t ObservedVoxels::add_scan(const Eigen::Vector3d& origin, std::span<const Eigen::Vector3f> points,
                                     std::vector<std::uint32_t>& fresh) {
  const std::size_t before = fresh.size();
  for (const Eigen::Vector3f& q : points) {
    for_each_segment_voxel(lattice_, origin, q.cast<double>(), [&](std::size_t index) {
      if (seen_[index] != 0) return;
      seen_[index] = 1;
      fresh.push_back(static_cast<std::uint32_t>(index));
    });
  }
  observed_ += fresh.size() - before;
  return fresh.size() - before;
}

}  // namespace speleo::explore
