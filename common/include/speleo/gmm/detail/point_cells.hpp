#pragma once
/// @file point_cells.hpp
/// @brief Sufficient statistics of points binned into voxels: what the fast EM runs on.
///
/// A cell keeps its point count, mean and within-cell covariance. EM on cells, with all points of a
/// cell sharing one responsibility vector (Verbeek, Nunnink & Vlassis 2006, "Accelerated EM-based
/// clustering of large data sets"), maximises a lower bound of the full-data likelihood and uses every
/// point: the within-cell covariance enters both the E-step and the M-step, so covariances do not shrink.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "speleo/sensors/depth_image.hpp"

namespace speleo::gmm::detail {

/// Cells in structure-of-arrays form, coordinates relative to @ref origin.
struct PointCells {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< the points' centroid
  double voxel_size = 0.0;                           ///< metres; 0 = one cell per point
  std::vector<float> n;                              ///< points in the cell
  std::vector<float> mx, my, mz;                     ///< cell mean
  std::vector<float> sxx, sxy, sxz, syy, syz, szz;   ///< within-cell covariance (1/n convention)

  [[nodiscard]] std::size_t size() const { return n.size(); }
  [[nodiscard]] double total_points() const;
};

/// Bins points into cells, keeping its storage between calls (a robot fits a frame every 33 ms:
/// fresh multi-megabyte buffers per frame would cost page faults, not arithmetic).
class CellAggregator {
 public:
  CellAggregator();
  ~CellAggregator();
  CellAggregator(CellAggregator&&) noexcept;
  CellAggregator& operator=(CellAggregator&&) noexcept;
  /// See aggregate_points(); the result stays valid until the next call.
  [[nodiscard]] const PointCells& aggregate(const sensors::PointCloud& points, std::size_t target_cells);
  /// The cells of the last aggregate() merged into coarser voxels (about @p target_cells of them; a
  /// whole multiple of the fine voxel is not required: each fine cell goes to the coarse voxel holding
  /// its mean, sums combined exactly). @p parent receives each fine cell's coarse cell. When the fine
  /// cells are single points or already at most @p target_cells, the coarse cells are the fine ones.
  /// Valid until the next aggregate() or coarsen().
  [[nodiscard]] const PointCells& coarsen(std::size_t target_cells, std::vector<std::uint32_t>& parent);

 public:
  struct Storage;  ///< (opaque)

 private:
  std::unique_ptr<Storage> storage_;
};

/// Bins @p points into cubic voxels, choosing the voxel size so that there are about @p target_cells
/// cells (within a factor of ~1.5). target_cells = 0 makes one cell per point (exact EM).
[[nodiscard]] PointCells aggregate_points(const sensors::PointCloud& points, std::size_t target_cells);

}  // namespace speleo::gmm::detail
