#pragma once
/// @file ground_truth.hpp
/// @brief Ground truth for scoring maps: occupied and free voxels of a world, and interior points.
///
/// Occupied: a voxel is occupied when a triangle of the mesh overlaps the closed voxel box (exact
/// separating-axis triangle–box test, Akenine-Möller), so a closed surface gives a voxel shell that a
/// 6-connected walk cannot cross.
///
/// Free ("inside the cave"): a voxel that is not occupied is free when it is
///  (a) *enclosed*: of 26 rays from its centre (towards the 26 neighbour voxels), at least
///      `enclosure_fraction` hit the mesh within `enclosure_range_m` — this is what stops open tiles,
///      tunnel entrances and gaps between tiles from counting the outside world as cave; and
///  (b) 6-connected through enclosed, non-occupied voxels to a seed: the given seeds, else the world's
///      interior points (procedural caves), else every voxel on a coarse lattice (every 4th voxel) whose
///      26 rays all hit.
/// Everything else is `outside` (rock, or open air beyond the cave).

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::sim {

enum class VoxelState : std::uint8_t { outside = 0, occupied = 1, free = 2 };

/// @brief A dense voxel grid over a box; voxel (i, j, k) spans origin + [i, i+1) * resolution, etc.
struct VoxelGrid {
  double resolution_m = 0.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< min corner of voxel (0, 0, 0)
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  std::vector<VoxelState> cells;  ///< x fastest, then y, then z

  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * size.y() + j) * size.x() + i;
  }
  [[nodiscard]] bool in_grid(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < size.x() && j < size.y() && k < size.z();
  }
  [[nodiscard]] VoxelState at(int i, int j, int k) const { return cells[index(i, j, k)]; }
  [[nodiscard]] Eigen::Vector3d centre(int i, int j, int k) const {
    return origin + (Eigen::Vector3d(i, j, k) + Eigen::Vector3d::Constant(0.5)) * resolution_m;
  }
  /// Voxel holding @p p, or nullopt outside the grid.
  [[nodiscard]] std::optional<Eigen::Vector3i> voxel_of(const Eigen::Vector3d& p) const;
  [[nodiscard]] std::size_t count(VoxelState s) const;
  /// Volume of the voxels in state @p s, m^3.
  [[nodiscard]] double volume(VoxelState s) const;
};

struct GroundTruthOptions {
  double resolution_m = 0.25;
  double enclosure_fraction = 0.9;  ///< of the 26 rays that must hit for a voxel to be enclosed
  double enclosure_range_m = 60.0;
  std::vector<Eigen::Vector3d> seeds;  ///< free-space seeds (see the file comment)
  std::size_t max_voxels = 400'000'000;

  /// @throws std::invalid_argument naming the field.
  void validate() const;
};

/// Occupied voxels only (everything else `outside`); the grid covers the mesh's box plus one voxel.
/// @throws std::invalid_argument for a bad resolution, an empty mesh or more than @p max_voxels voxels.
[[nodiscard]] VoxelGrid occupied_voxels(const TriangleMesh& mesh, double resolution_m,
                                        std::size_t max_voxels = 400'000'000);

/// Occupied voxels as lattice keys, without a dense grid (for fine resolutions over a whole cave): voxel
/// key k is the closed box [k, k + 1] * resolution per axis (the lattice anchored at 0: OctoMap's voxel
/// boundaries, occupancy::Lattice's corners), kept when a triangle overlaps it (the same test as
/// occupied_voxels). Sorted by (z, y, x), unique.
/// @throws std::invalid_argument for a bad resolution or an empty mesh.
[[nodiscard]] std::vector<Eigen::Vector3i> occupied_voxel_keys(const TriangleMesh& mesh, double resolution_m);

/// Occupied and free voxels (see the file comment). @p scene must be built from @p world.mesh.
[[nodiscard]] VoxelGrid ground_truth_voxels(const World& world, const RayScene& scene,
                                            const GroundTruthOptions& options = {});

/// Whether the closed box [lo, hi] and the triangle (a, b, c) overlap (separating-axis test).
[[nodiscard]] bool triangle_box_overlap(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        const Eigen::Vector3d& c);

/// Whether at least @p fraction of 26 rays from @p p hit the scene within @p range.
[[nodiscard]] bool enclosed(const RayScene& scene, const Eigen::Vector3d& p, double fraction, double range);

/// Up to @p count points inside the cave, at least @p clearance_m from every wall (checked along the 26
/// directions): the world's interior points when it has them, else enclosed random points of its box.
/// Deterministic for a seed.
[[nodiscard]] std::vector<Eigen::Vector3d> sample_interior_points(const World& world, const RayScene& scene,
                                                                  std::size_t count, std::uint64_t seed = 1,
                                                                  double clearance_m = 0.5);

}  // namespace speleo::sim
