#pragma once
/// @file time_to_coverage.hpp
/// @brief Time to reach coverage levels, and its mean and 95 % confidence half-width over trials.
///
/// A trial's time to a level is the first time its coverage curve reaches it, linearly interpolated
/// between the last sample below and the first sample at or above the level. A trial that never reaches
/// the level is counted at its duration (a lower bound of its time, so the mean is then a lower bound
/// too); how many trials reached each level is reported beside it.
///
/// ci95 is the Student-t half-width t_{0.975, n-1} s / sqrt(n) with s the sample standard deviation of
/// the n trials' times; undefined (nothing) for a single trial.

#include <cstddef>
#include <optional>
#include <vector>

namespace speleo::explore {

struct CoverageSample {
  double time = 0.0;      ///< seconds
  double coverage = 0.0;  ///< 0..1
};

/// First time @p curve (ascending times) reaches @p level (see the file comment), or nothing.
[[nodiscard]] std::optional<double> time_to_reach(const std::vector<CoverageSample>& curve, double level);

/// t_{0.975, df}: the two-sided 95 % Student-t quantile (table to 30, Cornish–Fisher beyond).
/// @throws std::invalid_argument for df = 0.
[[nodiscard]] double t_quantile_975(std::size_t df);

struct LevelSummary {
  double mean = 0.0;           ///< seconds (unreached trials counted at their duration)
  std::optional<double> ci95;  ///< seconds; nothing for one trial
  std::size_t reached = 0;     ///< trials that reached the level
  std::size_t trials = 0;
};

/// Summary of per-trial times (nothing: never reached, counted at @p censor_at).
/// @throws std::invalid_argument when @p times is empty.
[[nodiscard]] LevelSummary summarise(const std::vector<std::optional<double>>& times, double censor_at);

}  // namespace speleo::explore
