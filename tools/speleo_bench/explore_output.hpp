#pragma once
/// @file explore_output.hpp
/// @brief What both modes of `speleo-bench explore` write alike (explore_bench.hpp): the rate keys, the
/// per-trial CSV (coverage curve, each robot's bytes sent and received and position), the plots and the
/// time-to-coverage levels.

#include <array>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/baselines/line_plot.hpp"
#include "speleo/explore/exploration_team.hpp"

namespace speleo::bench {

inline constexpr double kCoverageLevels[] = {0.25, 0.50, 0.75, 0.85};
inline constexpr const char* kCoverageLevelKeys[] = {"25", "50", "75", "85"};

/// A per-robot link limit: its key in the results ("0.25", "unlimited") and bytes per second.
struct ExploreRate {
  std::string key;
  double bytes_per_second = std::numeric_limits<double>::infinity();  ///< infinity: unlimited
};
/// "unlimited" or a positive number of Mbit/s. @throws std::invalid_argument naming --rate.
[[nodiscard]] ExploreRate parse_explore_rate(const std::string& text);

/// trials/<method>_<rate>_trial<k>.csv's name.
[[nodiscard]] std::string trial_csv_name(const std::string& method, const std::string& rate, int trial);
/// `time_s,coverage` then per robot i (0-based): `roboti_sent_bytes,roboti_received_bytes,roboti_x,_y,_z`.
[[nodiscard]] std::string trial_csv(const explore::TrialResult& result);

/// The first time @p result reaches each level (null: never), keyed "25" ... "85".
[[nodiscard]] nlohmann::json trial_levels_json(const explore::TrialResult& result);

/// One method x rate over its trials: `levels` ({"25": {"mean", "ci95"}, ...}; unreached trials counted at
/// @p duration_s) and `reached` ({"25": trials that reached it, ...}).
struct LevelsJson {
  nlohmann::json levels, reached;
};
[[nodiscard]] LevelsJson summarise_levels(const std::vector<explore::TrialResult>& trials, double duration_s);

/// plots/coverage_<method>_<rate>.png (up to 6 trials and their mean) and plots/data_<method>_<rate>.png
/// (trial 1's bytes sent and received per robot, as the paper's Fig. 5); the mean curve is appended to
/// @p means.
void write_explore_plots(const std::filesystem::path& dir, const std::string& method, const std::string& rate,
                         const std::vector<explore::TrialResult>& trials,
                         std::vector<baselines::PlotSeries>& means);
/// plots/coverage_mean.png: every configuration's mean curve.
void write_mean_plot(const std::filesystem::path& dir, const std::vector<baselines::PlotSeries>& means);

}  // namespace speleo::bench
