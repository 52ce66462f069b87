#pragma once
/// @file batched_walk.hpp
/// @brief OctoMap's voxel walk (computeRayKeys' incremental phase) for many rays at once, several rays per
/// loop iteration, on linear indices of a dense window; used by OccupancyGrid::insert_points.
///
/// Each ray is first set up exactly as computeRayKeys does (detail::setup_ray), then reduced to what the
/// walk needs: per axis the double t_max and t_delta, the signed change of the linear index per step, the
/// origin's and the end's linear index and the float length. The walk repeats OctoMap's operations per ray
/// (the same double comparisons with the same tie-breaking, t_max += t_delta, both stopping rules), so the
/// voxels it visits are computeRayKeys' voxels whatever the kernel (scalar, or AVX2 lanes: IEEE-identical
/// operations; indices as exact int64). The AVX2 walk steps a group of four rays until all four have ended
/// (ended lanes write a scratch byte), two groups interleaved, so rays are handed to it in order of their
/// step count (order_by_steps) to keep the lanes busy.
///
/// Precondition of every prepared ray: the origin's voxel and every voxel of the end voxel's 3x3x3
/// neighbourhood lie in the window. Each key moves monotonically from the origin's key towards the end's
/// key, and rounding can carry an axis at most one voxel past the end's key before the length rule stops
/// the walk, so every visited voxel lies in the window and no bounds test is needed on the way.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace speleo::occupancy::detail {

/// @brief One ray ready for walk_rays (see the file comment).
struct PreparedRay {
  double t_max[3];
  double t_delta[3];
  std::int64_t index_step[3];  ///< signed change of the linear index per step on each axis
  std::int64_t index;          ///< linear index of the origin's voxel
  std::int64_t end_index;      ///< linear index of the end's voxel
  double length;               ///< OctoMap's float length, widened
};

/// @brief detail::setup_ray's terms that depend on the origin only, shared by a batch's rays.
struct OriginTerms {
  double up[3];            ///< (voxel centre + (float)(resolution / 2)) - origin, per axis
  double down[3];          ///< (voxel centre + -(float)(resolution / 2)) - origin, per axis
  std::int64_t stride[3];  ///< change of the linear index per voxel on each axis
  double resolution;
  std::int64_t index;  ///< linear index of the origin's voxel
};

/// @brief Rays from one origin staged for prepare_rays, structure of arrays.
struct StagedRays {
  const float* d[3];               ///< end - origin per axis (float, as OctoMap)
  const std::uint32_t* end_index;  ///< linear index of each end's voxel
  std::size_t count;
};

/// @brief What stage_simple_points needs of the grid and the batch's origin (in the window).
struct StageGeometry {
  double anchor[3];  ///< the lattice's anchor
  double inverse_resolution;
  std::uint32_t offset[3];       ///< the window's offset (lattice key of cell 0), as uint32
  std::uint32_t dims[3];         ///< the window's size; each >= 3
  std::uint32_t origin_cell[3];  ///< the origin's cell
  float origin[3];
};

/// @brief Where stage_simple_points writes: staged rays (StagedRays' arrays, and the Manhattan key distance
/// of each), the end voxels as hits, and the box of the ends' cells (widened).
struct StageTarget {
  float* d[3];
  std::uint32_t* end_index;
  std::uint32_t* steps;
  std::uint32_t* hits;
  std::uint32_t lo[3], hi[3];
};

enum class WalkKernel : std::uint8_t {
  automatic,  ///< avx2 when this CPU has it, else scalar
  scalar,     ///< one ray at a time, any CPU
  avx2,       ///< two groups of four rays per iteration (AVX2)
};

/// The kernel walk_rays runs for @p requested on this CPU: a kernel the CPU lacks falls back to the next
/// narrower one.
[[nodiscard]] WalkKernel resolve_kernel(WalkKernel requested);

/// Sets out[0 .. rays.count) to the staged rays set up as detail::setup_ray does, operation for operation
/// (the AVX2 kernel does four rays per iteration with the same IEEE operations). Each ray's end must lie in
/// another voxel than the origin's.
void prepare_rays(const OriginTerms& origin, const StagedRays& rays, PreparedRay* out,
                  WalkKernel kernel = WalkKernel::automatic);

/// insert_points' per-point work without max_range, four points at a time, for the leading points of
/// @p points (count of them) that are simple: finite, keys within +-kMaxLatticeKey, end cell with its 3x3x3
/// in the window and in another voxel than the origin's. Stops at the first four that are not all simple
/// (or fewer than four left); returns how many it staged (a multiple of 4; 0 without AVX2).
[[nodiscard]] std::size_t stage_simple_points(const StageGeometry& geometry, const float* points,
                                              std::size_t count, StageTarget& target,
                                              WalkKernel kernel = WalkKernel::automatic);

/// Sets marks[i] = @p value for every voxel i the rays visit (the origin's voxel first, the end's voxel
/// never), walking rays[order[0]], rays[order[1]], ... (the marks do not depend on the order; the AVX2
/// kernel walks four rays until all four end, so rays of similar length side by side waste fewer steps).
/// @p marks must hold one byte past the window's last index: ended SIMD lanes write there.
void walk_rays(std::span<const PreparedRay> rays, std::span<const std::uint32_t> order, std::uint8_t* marks,
               std::uint32_t window_size, std::uint8_t value, WalkKernel kernel = WalkKernel::automatic);

/// Sets @p order to 0 .. steps.size() - 1 sorted (stably) by @p steps, each ray's step count or an estimate
/// of it (such as the Manhattan distance between the keys of its origin and its end); a counting sort,
/// steps beyond 1023 counted as 1023.
void order_by_steps(std::span<const std::uint32_t> steps, std::vector<std::uint32_t>& order);

}  // namespace speleo::occupancy::detail
