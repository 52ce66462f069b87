#pragma once
/// @file sparse_occupancy_map.hpp
/// @brief An unbounded, block-sparse log-odds map with exactly OccupancyGrid's update semantics (OctoMap's
/// sensor model and insertPointCloud batch rules, the same DDA traversal and truncation), for maps too
/// large for a dense window: a whole mission at 0.025 m.
///
/// Storage is 8 x 8 x 8 voxel blocks, allocated when a ray first touches them (4 + 1 bytes per voxel of a
/// touched block). Keys are limited to |key| < 2^20 per axis (about 26 km at 0.025 m); rays with an end
/// beyond are rejected, as the dense grid rejects keys beyond its lattice range. With the same options a
/// dense OccupancyGrid whose window holds every touched voxel ends bit-identical (tested), and each batch's
/// changes are the cells the grid would record between mark_changes and changes().

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::occupancy {

/// Largest |key| component the sparse map accepts.
inline constexpr std::int32_t kSparseMaxKey = (1 << 20) - 1;

/// @brief One voxel and its log-odds.
struct KeyedLogOdds {
  VoxelKey key = VoxelKey::Zero();
  float log_odds = 0.0f;
};

/// @brief Whether @p a precedes @p b in (z, y, x) order: ascending linear index in any x-fastest window.
[[nodiscard]] inline bool key_less(const VoxelKey& a, const VoxelKey& b) {
  if (a.z() != b.z()) return a.z() < b.z();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.x() < b.x();
}

/// @brief Block-sparse log-odds map (see the file comment).
class SparseOccupancyMap {
 public:
  /// Uses @p options' resolution, lattice anchor and sensor model; dims and centre are ignored.
  /// @throws std::invalid_argument when the options are invalid.
  explicit SparseOccupancyMap(const OccupancyGridOptions& options);
  ~SparseOccupancyMap();
  SparseOccupancyMap(SparseOccupancyMap&&) noexcept;
  SparseOccupancyMap& operator=(SparseOccupancyMap&&) noexcept;

  [[nodiscard]] const Lattice& lattice() const { return lattice_; }
  [[nodiscard]] double resolution() const { return lattice_.resolution(); }

  /// One batch (a scan), as OccupancyGrid::insert_points. The batch's changes replace last_changes().
  InsertStats insert_points(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points,
                            const InsertOptions& options = {});
  /// Voxels whose value the last insert_points changed, with their new values, in key_less order.
  [[nodiscard]] const std::vector<KeyedLogOdds>& last_changes() const { return changes_; }

  /// Log-odds of a voxel (0: unknown, never observed).
  [[nodiscard]] float log_odds(const VoxelKey& key) const;
  [[nodiscard]] Occupancy classify(float log_odds) const;
  /// Every voxel with a non-zero value, in key_less order.
  [[nodiscard]] std::vector<KeyedLogOdds> known_voxels() const;
  /// Voxels of each class (unknown counts only voxels of allocated blocks).
  [[nodiscard]] std::array<std::size_t, 3> counts() const;
  [[nodiscard]] std::size_t block_count() const { return blocks_.size(); }
  /// Bytes held by the blocks.
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  struct Block;
  Block* block_for(const std::int32_t key[3]);
  void trace(const Eigen::Vector3f& origin, const Eigen::Vector3f& end, bool hit);
  void mark(const std::int32_t key[3], bool hit);
  void commit_batch(InsertStats& stats);

  Lattice lattice_;
  float hit_ = 0, miss_ = 0, clamp_min_ = 0, clamp_max_ = 0, occupied_ = 0, free_ = 0;
  std::unordered_map<std::uint64_t, std::unique_ptr<Block>> blocks_;
  std::uint64_t cached_id_ = ~std::uint64_t{0};
  Block* cached_ = nullptr;
  struct Touched {
    Block* block;
    std::uint16_t cell;
  };
  std::vector<Touched> touched_;
  std::vector<KeyedLogOdds> changes_;
};

}  // namespace speleo::occupancy
