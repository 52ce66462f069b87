#pragma once
/// @file mission_evaluate.hpp
/// @brief `speleo-bench evaluate --mission`: the paper's communication table (§3.2, stab:rapps_comm) on a
/// full simulated flight of a mission file — cumulative map bytes and their transmit time over a
/// 0.25 Mbit/s link at 25 / 50 / 75 / 100 % of the flight, for GMM keyframes (paper form and compact) and
/// for the occupancy-grid (OG) and OctoMap (OM) change sets at 0.025 / 0.05 / 0.1 m — and the occupancy
/// fidelity of each final map against the simulator's ground truth. Offline and in-process: the mission's
/// robots, world, camera and keyframe rule, no DDS. See docs/evaluation.md for the definitions.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace speleo::bench {

struct MissionEvaluateOptions {
  std::filesystem::path mission;                         ///< mission YAML (deploy/missions/*.yaml)
  std::filesystem::path output;                          ///< results folder (created)
  std::uint64_t seed = 1;                                ///< GMM occupancy reconstruction sampling
  std::vector<double> resolutions = {0.025, 0.05, 0.1};  ///< OG / OM / fidelity voxel edges, metres
  double link_bits_per_second = 0.25e6;                  ///< the paper's channel
  /// OM's own trees: at resolutions >= this each robot's OcTree is built by insertPointCloud from every
  /// frame's points (OctoMap's own raytracing: slow at fine resolutions); below it, from the robot's change
  /// sets as a receiver rebuilds it (OcTree::setNodeValue of every voxel's last value, pruned). OM is scored
  /// from those trees, never from OG's map.
  double om_insert_min_resolution = 0.05;
  bool quiet = false;  ///< no progress bar
  /// Non-empty: a `speleo-mission run` output folder of the same mission file, compared with the offline
  /// flight into end_to_end.json (mission_run_compare.hpp); its baseline resolution is evaluated too.
  std::filesystem::path run;
  /// Non-empty: also write the relay's offered load per method and resolution here (write_mission_products).
  std::filesystem::path products;
};

/// Runs the evaluation, writes mission_table.json, mission_table.md, run.json and PNG plots into
/// options.output, prints the Markdown table; returns the process exit code.
/// @throws io::ReadError for a bad mission file; std::invalid_argument for a mission it cannot simulate.
[[nodiscard]] int run_mission_evaluate(const MissionEvaluateOptions& options);

}  // namespace speleo::bench
