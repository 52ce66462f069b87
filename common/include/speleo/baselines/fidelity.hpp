#pragma once
/// @file fidelity.hpp
/// @brief Scoring maps: occupancy precision / recall / F1 on voxel sets, and the symmetric Chamfer distance
/// between point clouds (exact nearest neighbours through a k-d tree).
///
/// Occupancy scores compare two sets of voxels on one lattice: the voxels a map calls occupied (predicted)
/// and the ground-truth occupied voxels (truth). Only voxels that either side calls occupied take part:
/// TP = |predicted ∩ truth|, FP = |predicted \ truth|, FN = |truth \ predicted|; precision = TP / (TP + FP),
/// recall = TP / (TP + FN), F1 = 2 TP / (2 TP + FP + FN). A voxel the map leaves unknown or calls free is
/// simply not in the predicted set (it counts as a miss when truth has it). Empty denominators give 0
/// (F1 of two empty sets is defined as 1).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::baselines {

/// Largest |key| a packed voxel key holds (21 bits per axis, two's complement offset).
inline constexpr std::int32_t kMaxPackedKey = (1 << 20) - 1;

/// Packs a lattice key (each |component| <= kMaxPackedKey) into one ordered 64-bit integer.
[[nodiscard]] constexpr std::uint64_t pack_key(std::int32_t x, std::int32_t y, std::int32_t z) {
  constexpr std::int64_t bias = 1 << 20;
  return (static_cast<std::uint64_t>(z + bias) << 42) | (static_cast<std::uint64_t>(y + bias) << 21) |
         static_cast<std::uint64_t>(x + bias);
}
[[nodiscard]] occupancy::VoxelKey unpack_key(std::uint64_t packed);

/// @brief A set of voxels of one lattice: sorted, unique packed keys.
struct VoxelSet {
  std::vector<std::uint64_t> keys;
  [[nodiscard]] std::size_t size() const { return keys.size(); }
  /// Sorts and removes duplicates.
  void normalise();
};

/// Voxels of @p lattice holding at least one of @p points (non-finite points are skipped).
/// @throws std::invalid_argument when a key exceeds kMaxPackedKey.
[[nodiscard]] VoxelSet voxels_of_points(std::span<const Eigen::Vector3f> points,
                                        const occupancy::Lattice& lattice);

/// Voxels of the grid's window that it classifies occupied (OccupancyGrid::occupancy), as lattice keys.
[[nodiscard]] VoxelSet occupied_voxels(const occupancy::OccupancyGrid& grid);

struct OccupancyScores {
  std::size_t true_positives = 0;
  std::size_t false_positives = 0;
  std::size_t false_negatives = 0;
  double precision = 0.0;
  double recall = 0.0;
  double f1 = 0.0;
};

/// Scores @p predicted against @p truth (see the file comment). Both must be normalised.
[[nodiscard]] OccupancyScores score_occupancy(const VoxelSet& predicted, const VoxelSet& truth);

/// @brief A static 3-D k-d tree over a point cloud for exact nearest-neighbour queries (double distances).
class KdTree {
 public:
  /// Builds over the finite points of @p points (copied).
  explicit KdTree(std::span<const Eigen::Vector3f> points);
  [[nodiscard]] std::size_t size() const { return points_.size(); }
  /// Squared Euclidean distance from @p q to its nearest point; +infinity when the tree is empty.
  [[nodiscard]] double nearest_squared_distance(const Eigen::Vector3f& q) const;

 private:
  struct Node {
    std::uint32_t begin, end;  // points_[begin, end)
    std::int32_t left = -1, right = -1;
    int axis = 0;
    float split = 0.0f;
  };
  std::int32_t build(std::uint32_t begin, std::uint32_t end, int depth);
  void search(std::int32_t node, const Eigen::Vector3f& q, double& best) const;
  std::vector<Eigen::Vector3f> points_;
  std::vector<Node> nodes_;
};

/// @brief Symmetric Chamfer distance: mean over a of min_b |a - b| plus mean over b of min_a |a - b|
/// (Euclidean, not squared, metres), with the two one-sided means kept apart.
struct ChamferDistance {
  double a_to_b = 0.0;  ///< mean distance from each point of A to its nearest in B
  double b_to_a = 0.0;
  double symmetric = 0.0;  ///< a_to_b + b_to_a
};

/// @throws std::invalid_argument when either cloud has no finite point.
[[nodiscard]] ChamferDistance chamfer_distance(std::span<const Eigen::Vector3f> a,
                                               std::span<const Eigen::Vector3f> b);

}  // namespace speleo::baselines
