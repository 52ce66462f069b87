#pragma once
/// @file occupied_outputs.hpp
/// @brief The occupied-voxel files of a fused baseline map, written the same way by the robot agent
/// (BaselineAgent::write_outputs) and the mothership (BaselineReceiver::export_to).

#include <cstddef>
#include <filesystem>

#include "speleo/baselines/change_set_fusion.hpp"

namespace speleo::baselines {

/// @brief Writes @p fusion's occupied voxels into @p dir: `baseline_occupied.ply` (the fused occupied
/// voxels' centres, mission frame, at @p resolution) and `baseline_occupied_keys.csv` (`map,x,y,z`: the
/// fused occupied keys as map `fused`, then each source's own occupied keys under its id), each atomically.
/// Returns how many voxels the fused map calls occupied.
/// @throws std::runtime_error naming the file when writing fails.
std::size_t write_occupied_outputs(const ChangeSetFusion& fusion, double resolution,
                                   const std::filesystem::path& dir);

}  // namespace speleo::baselines
