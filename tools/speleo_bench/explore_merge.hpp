#pragma once
/// @file explore_merge.hpp
/// @brief `speleo-bench explore-merge OUT IN...`: sweeps run in parts (other seeds, other methods or rates,
/// one process per core) as one sweep. Reads each IN/summary.json as `speleo-bench explore` wrote it,
/// refuses parts that differ in what makes trials comparable (mode, world, robots, duration, planner
/// budget, frame rate, truth resolution) or that repeat a method x rate x seed, and writes OUT as the
/// sweep would have: summary.json (every trial, ordered by seed, its CSV copied into OUT/trials and renamed
/// by its new place), time_to_coverage.json (levels recomputed over all the trials: explore::summarise),
/// plots (fast-mode CSVs), and two things the parts alone cannot give:
///  - `paired`: for each rate run with both gmm and og, GMM's time minus OG's on the same seeds, per level
///    (mean and 95 % half-width over the pairs, unreached levels counted at the duration as in the means,
///    in how many pairs GMM was faster, and the two-sided exact binomial sign test of that split, which
///    asks nothing of the differences' distribution);
///  - `collisions`: per configuration, the trials with cave or robot contact and the steps of each.

#include <filesystem>
#include <vector>

namespace speleo::bench {

struct ExploreMergeOptions {
  std::vector<std::filesystem::path> inputs;  ///< folders written by speleo-bench explore
  std::filesystem::path output;
};

/// @returns 0; 2 for parts that cannot be merged (the message names the file and the field).
/// @throws io::ReadError for a missing or malformed summary.json or trial CSV.
[[nodiscard]] int run_explore_merge(const ExploreMergeOptions& options);

}  // namespace speleo::bench
