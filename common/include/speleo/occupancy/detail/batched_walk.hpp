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
/// operations).
///
/// Precondition of every prepared ray: the origin's voxel and every voxel of the end voxel's 3x3x3
/// neighbourhood lie in the window. Each key moves monotonically from the origin's key towards the end's
/// key, and rounding can carry an axis at most one voxel past the end's key before the length rule stops
/// the walk, so every visited voxel lies in the window and no bounds test is needed on the way.

#include <cstddef>
#include <cstdint>
#include <span>

namespace speleo::occupancy::detail {

/// @brief One ray ready for walk_rays (see the file comment).
struct PreparedRay {
  double t_max[3];
  double t_delta[3];
  double index_step[3];  ///< signed change of the linear index per step on each axis (exact in double)
  double index;          ///< linear index of the origin's voxel
  double end_index;      ///< linear index of the end's voxel
  double length;         ///< OctoMap's float length, widened
};

enum class WalkKernel : std::uint8_t {
  automatic,  ///< avx2 when this CPU has it, else scalar
  scalar,     ///< one ray at a time, any CPU
  avx2,       ///< two groups of four rays per iteration (AVX2)
};

/// The kernel walk_rays runs for @p requested on this CPU: a kernel the CPU lacks falls back to the next
/// narrower one.
[[nodiscard]] WalkKernel resolve_kernel(WalkKernel requested);

/// Sets marks[i] = @p value for every voxel i the rays visit (the origin's voxel first, the end's voxel
/// never). @p marks must hold one byte past the window's last index: idle SIMD lanes write there.
void walk_rays(std::span<const PreparedRay> rays, std::uint8_t* marks, std::uint32_t window_size,
               std::uint8_t value, WalkKernel kernel = WalkKernel::automatic);

}  // namespace speleo::occupancy::detail
