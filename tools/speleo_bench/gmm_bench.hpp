#pragma once
/// @file gmm_bench.hpp
/// @brief `speleo-bench gmm`: fast EM beside the reference EM on a real depth frame, same process.

#include <filesystem>
#include <string>

namespace speleo::bench {

struct GmmBenchOptions {
  std::filesystem::path input;  ///< organised cloud (.pcd/.ply) or empty for the synthetic tunnel
  int components = 100;
  int repeats = 5;             ///< fast fits per seed (median reported)
  int seeds = 5;               ///< seeds 1..N: the likelihood is averaged over them
  int budget_iterations = 30;  ///< the robots' configuration (mission gmm.max_iterations)
  int reference_iterations = 100;
  /// gmm::EmOptions::split_merge_moves of the fast fitter (0 = off; 2 = its default)
  int split_merge_moves = 2;
  bool skip_full_reference = false;  ///< skip the slow reference at full resolution
  std::filesystem::path output;      ///< JSON results (written atomically); empty = stdout only
};

/// Runs the benchmark, prints a Markdown table, returns the process exit code.
[[nodiscard]] int run_gmm_bench(const GmmBenchOptions& options);

}  // namespace speleo::bench
