#include "explore_bench.hpp"

#include <time.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "explore_dds.hpp"
#include "explore_output.hpp"
#include "machine_info.hpp"
#include "progress_bar.hpp"
#include "speleo/baselines/line_plot.hpp"
#include "speleo/explore/exploration_team.hpp"
#include "speleo/explore/time_to_coverage.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::bench {
namespace {

nlohmann::json trial_json(const explore::TrialResult& r, std::uint64_t seed, const std::string& csv) {
  nlohmann::json robots = nlohmann::json::array();
  for (const explore::RobotResult& x : r.robots) {
    robots.push_back({{"id", x.id},
                      {"frames", x.frames},
                      {"keyframes", x.keyframes},
                      {"offered_messages", x.link.offered_messages},
                      {"dropped_messages", x.link.dropped_messages},
                      {"delivered_messages", x.link.delivered_messages},
                      {"offered_bytes", x.link.offered_bytes},
                      {"dropped_bytes", x.link.dropped_bytes},
                      {"delivered_bytes", x.link.delivered_bytes},
                      {"received_bytes", x.received_bytes},
                      {"received_messages", x.received_messages},
                      {"rejected_messages", x.rejected_messages},
                      {"plans", x.explorer.cycles},
                      {"plan_fallbacks", x.explorer.fallbacks},
                      {"emergency_stops", x.explorer.emergency_stops},
                      {"inter_robot_rejections", x.explorer.inter_robot_rejected},
                      {"vertical_rejections", x.explorer.vertical_rejected},
                      {"distance_m", x.explorer.distance_m},
                      {"min_wall_clearance_m", x.min_wall_clearance_m},
                      {"cave_collisions", x.cave_collisions},
                      {"first_collision",
                       x.first_collision_time < 0.0
                           ? nlohmann::json(nullptr)
                           : nlohmann::json{{"time_s", x.first_collision_time},
                                            {"position",
                                             {x.first_collision_position.x(), x.first_collision_position.y(),
                                              x.first_collision_position.z()}},
                                            {"own_grid_said_free", x.first_collision_grid_free}}}});
  }
  const nlohmann::json levels = trial_levels_json(r);
  const double min_d = std::isfinite(r.min_robot_distance_m) ? r.min_robot_distance_m : -1.0;
  return {{"seed", seed},
          {"csv", "trials/" + csv},
          {"final_coverage", r.coverage.back().coverage},
          {"time_to_coverage_s", levels},
          {"cave_collisions", r.cave_collisions},
          {"robot_collisions", r.robot_collisions},
          {"cylinder_violations", r.cylinder_violations},
          {"min_robot_distance_m", min_d},
          {"cpu_s", r.cpu_s},
          {"robots", robots}};
}

}  // namespace

int run_explore_bench(const ExploreBenchOptions& options) {
  if (options.mode == "dds" || options.mode == "tc") return run_explore_dds(options);
  if (options.mode != "fast") {
    std::cerr << "speleo-bench explore: --mode must be fast, dds or tc (got '" << options.mode << "')\n";
    return 2;
  }
  std::vector<explore::ShareMethod> methods;
  std::vector<ExploreRate> rates;
  try {
    for (const std::string& m : options.methods) methods.push_back(explore::parse_share_method(m));
    for (const std::string& r : options.rates) rates.push_back(parse_explore_rate(r));
  } catch (const std::invalid_argument& e) {
    std::cerr << "speleo-bench explore: " << e.what() << "\n";
    return 2;
  }
  if (options.output.empty()) throw std::invalid_argument("--output is required");
  std::filesystem::create_directories(options.output / "trials");
  std::filesystem::create_directories(options.output / "plots");

  if (!options.quiet) std::fprintf(stderr, "loading %s and its ground truth...\n", options.world.c_str());
  const explore::ExplorationWorld world =
      explore::ExplorationWorld::load(options.world, options.truth_resolution_m);
  explore::TeamOptions base;
  base.robots = options.robots;
  base.duration_s = options.duration_s;
  base.frame_rate_hz = options.frame_rate_hz;
  base.explorer.planner.budget = options.budget;
  base.validate();

  const std::size_t runs = methods.size() * rates.size() * static_cast<std::size_t>(options.trials);
  ProgressBar bar(runs, !options.quiet);
  nlohmann::json ttc = nlohmann::json::object();
  nlohmann::json configs = nlohmann::json::array();
  std::vector<baselines::PlotSeries> means;
  std::size_t collisions = 0;
  for (const explore::ShareMethod method : methods) {
    const std::string mname = explore::to_string(method);
    for (const ExploreRate& rate : rates) {
      std::vector<explore::TrialResult> trials;
      nlohmann::json trial_list = nlohmann::json::array();
      for (int k = 0; k < options.trials; ++k) {
        explore::TeamOptions o = base;
        o.method = method;
        o.rate_bytes_per_second = rate.bytes_per_second;
        o.seed = options.seed + static_cast<std::uint64_t>(k);
        explore::ExplorationTeam team(world, o);
        trials.push_back(team.run());
        const explore::TrialResult& r = trials.back();
        collisions += r.cave_collisions + r.robot_collisions;
        const std::string csv = trial_csv_name(mname, rate.key, k + 1);
        io::write_file_atomic(options.output / "trials" / csv, trial_csv(r));
        trial_list.push_back(trial_json(r, o.seed, csv));
        char what[96];
        std::snprintf(what, sizeof what, "%s %s #%d: %.1f%% in %.0f s CPU", mname.c_str(), rate.key.c_str(),
                      k + 1, 100.0 * r.coverage.back().coverage, r.cpu_s);
        bar.step(what);
      }
      const LevelsJson sum = summarise_levels(trials, options.duration_s);
      ttc[mname][rate.key] = sum.levels;
      configs.push_back({{"method", mname},
                         {"rate", rate.key},
                         {"rate_bytes_per_second", std::isfinite(rate.bytes_per_second)
                                                       ? nlohmann::json(rate.bytes_per_second)
                                                       : nlohmann::json("unlimited")},
                         {"trials_reaching_level", sum.reached},
                         {"trials", trial_list}});
      write_explore_plots(options.output / "plots", mname, rate.key, trials, means);
    }
  }
  write_mean_plot(options.output / "plots", means);

  const MachineInfo machine = machine_info();
  const nlohmann::json summary = {
      {"benchmark", "speleo-bench explore"},
      {"mode", "fast"},
      {"world", options.world},
      {"robots", options.robots},
      {"trials", options.trials},
      {"duration_s", options.duration_s},
      {"seed", options.seed},
      {"planner_budget", options.budget},
      {"frame_rate_hz", options.frame_rate_hz},
      {"truth_resolution_m", options.truth_resolution_m},
      {"coverage_targets",
       world.truth.count(sim::VoxelState::free) + world.truth.count(sim::VoxelState::occupied)},
      {"unreached_counted_as",
       "a trial that never reaches a level counts at the trial's duration (a lower bound); "
       "trials_reaching_level says how many did"},
      {"machine",
       {{"cpu", machine.cpu},
        {"cores", machine.cores},
        {"compiler", machine.compiler},
        {"date_utc", machine.date_utc}}},
      {"configurations", configs}};
  io::write_file_atomic(options.output / "time_to_coverage.json", ttc.dump(2) + "\n");
  io::write_file_atomic(options.output / "summary.json", summary.dump(2) + "\n");
  std::printf("%s\n", ttc.dump(2).c_str());
  if (collisions > 0) {
    std::fprintf(stderr, "speleo-bench explore: %zu collision step(s) in the sweep (see summary.json)\n",
                 collisions);
  }
  return 0;
}

}  // namespace speleo::bench
