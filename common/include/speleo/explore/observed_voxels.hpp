#pragma once
/// @file observed_voxels.hpp
/// @brief The voxels one robot's own sensor rays have observed, on the lattice of a ground-truth grid but
/// without its states (so a robot process can keep it without computing the ground truth): what an
/// exploring speleo-robot records for `speleo-bench explore --mode dds` (issue 8, item 5), scored later
/// against the ground truth exactly as TeamCoverage scores the fast mode's rays.
///
/// A voxel is observed when a ray passes through it or ends in it: the same Amanatides–Woo traversal of the
/// segment clipped to the lattice's box as TeamCoverage (for_each_segment_voxel), so the same rays give the
/// same voxels in both modes.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/ground_truth.hpp"

namespace speleo::explore {

/// The geometry of a sim::VoxelGrid: voxel (i, j, k) spans origin + [i, i + 1) x resolution per axis.
struct CoverageLattice {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  double resolution_m = 0.0;

  [[nodiscard]] static CoverageLattice of(const sim::VoxelGrid& grid) {
    return {grid.origin, grid.size, grid.resolution_m};
  }
  [[nodiscard]] std::size_t cells() const {
    return static_cast<std::size_t>(size.x()) * static_cast<std::size_t>(size.y()) *
           static_cast<std::size_t>(size.z());
  }
  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * static_cast<std::size_t>(size.y()) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(size.x()) +
           static_cast<std::size_t>(i);
  }
  [[nodiscard]] Eigen::Vector3i key(std::size_t index) const {
    const auto nx = static_cast<std::size_t>(size.x()), ny = static_cast<std::size_t>(size.y());
    return {static_cast<int>(index % nx), static_cast<int>((index / nx) % ny),
            static_cast<int>(index / (nx * ny))};
  }
  /// @throws std::invalid_argument unless the resolution is positive and finite, the origin finite and the
  /// size positive with at most 2^32 cells.
  void validate() const;
};

/// Calls @p visit(index) for every voxel of @p lattice that the segment @p origin -> @p end touches (the
/// segment clipped to the lattice's box; the end point's own voxel included), in order along the segment.
template <class Visit>
void for_each_segment_voxel(const CoverageLattice& lattice, const Eigen::Vector3d& origin,
                            const Eigen::Vector3d& end, Visit&& visit);

class ObservedVoxels {
 public:
  /// @throws std::invalid_argument from CoverageLattice::validate.
  explicit ObservedVoxels(const CoverageLattice& lattice);

  /// Marks the voxels every ray from @p origin to a point of @p points touches; appends the indices
  /// observed for the first time to @p fresh and returns how many there were.
  std::size_t add_scan(const Eigen::Vector3d& origin, std::span<const Eigen::Vector3f> points,
                       std::vector<std::uint32_t>& fresh);

  [[nodiscard]] const CoverageLattice& lattice() const { return lattice_; }
  [[nodiscard]] std::size_t observed() const { return observed_; }
  [[nodiscard]] bool seen(std::size_t index) const { return seen_[index] != 0; }

 private:
  CoverageLattice lattice_;
  std::vector<std::uint8_t> seen_;
  std::size_t observed_ = 0;
};

}  // namespace speleo::explore

#include "speleo/explore/detail/segment_voxels.inl"
