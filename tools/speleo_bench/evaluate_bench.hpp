#pragma once
/// @file evaluate_bench.hpp
/// @brief `speleo-bench evaluate --scan`: the paper's memory table (§3.1, stab:memory_table) on one real
/// cloud — GMM bytes beside the occupancy-grid (OG) and OctoMap (OM) baselines at 0.025 / 0.05 / 0.1 m —
/// with the occupancy fidelity of each against the raw scan, and fidelity-vs-bytes curves as K varies.
/// See docs/evaluation.md for the definitions.

#include <cstdint>
#include <filesystem>
#include <vector>

namespace speleo::bench {

struct EvaluateOptions {
  std::filesystem::path scan;    ///< .pcd / .ply cloud in the sensor frame (sensor at the origin)
  int components = 100;          ///< K of the memory table
  std::uint64_t seed = 1;        ///< EM seeding and GMM sampling
  std::filesystem::path output;  ///< results folder (created)
  std::vector<int> sweep = {25, 50, 100, 200, 400};  ///< K of the fidelity-vs-bytes curves (empty: none)
  bool quiet = false;                                ///< no progress bar
};

/// Runs the evaluation, writes memory_table.json, memory_table.md, curves.json, run.json and PNG plots
/// into options.output, prints the Markdown table; returns the process exit code.
[[nodiscard]] int run_evaluate(const EvaluateOptions& options);

}  // namespace speleo::bench
