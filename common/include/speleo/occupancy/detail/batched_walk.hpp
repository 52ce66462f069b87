#pragma once
/// @file batched_walk.hpp
/// @brief OctoMap's voxel walk (computeRayKeys' incremental phase) for many rays at once, several rays per
/// loop iteration, on linear indices of a dense window; used by OccupancyGrid::insert_points.
///
/// Each ray is first set up exactly as computeRayKeys does (detail::setup_ray), then reduced to what the
/// walk needs: per axis the double t_max and t_delta, the signed change of the linear index per step, the
/// origin's and the end's linear index and the float length. The walk repeats OctoMap's operations per ray
/// (the same double comparisons with the same tie-breaking, t_max += t_delta, both stopping rules), so the
/// voxels it visits are computeRayKeys' voxels whatever the kernel (scalar, or AVX2 lanes, IEEE-identical).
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
  automatic,  ///< AVX2 when the CPU has it, else scalar
  scalar,     ///< one ray at a time, any x86-64 or other CPU
  avx2,       ///< four rays per iteration; falls back to scalar when the CPU lacks AVX2
};

/// Whether walk_rays with @p kernel runs the AVX2 lanes on this CPU.
[[nodiscard]] bool walk_uses_avx2(WalkKernel kernel);

/// Sets marks[i] = @p value for every voxel i the rays visit (the origin's voxel first, the end's voxel
/// never). @p marks must hold one byte past the window's last index: idle AVX2 lanes write there.
void walk_rays(std::span<const PreparedRay> rays, std::uint8_t* marks, std::uint32_t window_size,
               std::uint8_t value, WalkKernel kernel = WalkKernel::automatic);

}  // namespace speleo::occupancy::detail
