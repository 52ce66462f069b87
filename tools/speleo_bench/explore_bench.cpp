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

#include "machine_info.hpp"
#include "progress_bar.hpp"
#include "speleo/baselines/line_plot.hpp"
#include "speleo/explore/exploration_team.hpp"
#include "speleo/explore/time_to_coverage.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::bench {
namespace {

constexpr double kLevels[] = {0.25, 0.50, 0.75, 0.85};
constexpr const char* kLevelKeys[] = {"25", "50", "75", "85"};

struct Rate {
  std::string key;  // "0.25", "unlimited"
  double bytes_per_second = std::numeric_limits<double>::infinity();
};

Rate parse_rate(const std::string& text) {
  if (text == "unlimited") return {"unlimited", std::numeric_limits<double>::infinity()};
  std::size_t used = 0;
  double mbit = 0.0;
  try {
    mbit = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(std::isfinite(mbit) && mbit > 0.0)) {
    throw std::invalid_argument("--rate: '" + text + "' is not a positive number of Mbit/s or 'unlimited'");
  }
  char key[32];
  std::snprintf(key, sizeof key, "%g", mbit);
  return {key, mbit * 1e6 / 8.0};
}

std::string csv_name(const std::string& method, const std::string& rate, int trial) {
  return method + "_" + rate + "_trial" + std::to_string(trial) + ".csv";
}

std::string trial_csv(const explore::TrialResult& r) {
  std::ostringstream out;
  out << "time_s,coverage";
  for (std::size_t i = 0; i < r.sent_bytes.size(); ++i)
    out << ",robot" << i << "_sent_bytes,robot" << i << "_received_bytes,robot" << i << "_x,robot" << i
        << "_y,robot" << i << "_z";
  out << "\n";
  char buf[64];
  for (std::size_t s = 0; s < r.coverage.size(); ++s) {
    std::snprintf(buf, sizeof buf, "%.3f,%.6f", r.coverage[s].time, r.coverage[s].coverage);
    out << buf;
    for (std::size_t i = 0; i < r.sent_bytes.size(); ++i) {
      const Eigen::Vector3d& p = r.robots[i].path[s];
      std::snprintf(buf, sizeof buf, ",%.0f,%.0f,%.3f,%.3f,%.3f", r.sent_bytes[i][s], r.received_bytes[i][s],
                    p.x(), p.y(), p.z());
      out << buf;
    }
    out << "\n";
  }
  return out.str();
}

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
  nlohmann::json levels = nlohmann::json::object();
  for (std::size_t l = 0; l < 4; ++l) {
    const auto t = explore::time_to_reach(r.coverage, kLevels[l]);
    levels[kLevelKeys[l]] = t ? nlohmann::json(*t) : nlohmann::json(nullptr);
  }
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

baselines::PlotSeries series(const std::string& label, std::array<std::uint8_t, 3> colour,
                             const std::vector<explore::CoverageSample>& c) {
  baselines::PlotSeries s{label, colour, {}, {}};
  for (const auto& x : c) {
    s.x.push_back(x.time);
    s.y.push_back(100.0 * x.coverage);
  }
  return s;
}

constexpr std::array<std::array<std::uint8_t, 3>, 8> kColours = {{{31, 119, 180},
                                                                  {255, 127, 14},
                                                                  {44, 160, 44},
                                                                  {214, 39, 40},
                                                                  {148, 103, 189},
                                                                  {140, 86, 75},
                                                                  {227, 119, 194},
                                                                  {127, 127, 127}}};

void write_plots(const std::filesystem::path& dir, const std::string& method, const std::string& rate,
                 const std::vector<explore::TrialResult>& trials, std::vector<baselines::PlotSeries>& means) {
  baselines::LinePlot cov;
  cov.title = "coverage " + method + " " + rate;
  cov.x_label = "time s";
  cov.y_label = "coverage %";
  std::vector<explore::CoverageSample> mean = trials.front().coverage;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    if (k < 6)
      cov.series.push_back(series("trial " + std::to_string(k + 1), kColours[k % 8], trials[k].coverage));
    for (std::size_t s = 0; s < mean.size(); ++s) {
      if (k > 0) mean[s].coverage += trials[k].coverage[std::min(s, trials[k].coverage.size() - 1)].coverage;
    }
  }
  for (auto& s : mean) s.coverage /= static_cast<double>(trials.size());
  cov.series.push_back(series("mean", {0, 0, 0}, mean));
  baselines::write_line_plot_png(cov, dir / ("coverage_" + method + "_" + rate + ".png"));
  means.push_back(series(method + " " + rate, kColours[means.size() % 8], mean));

  baselines::LinePlot data;  // the paper's Fig. 5 bottom: data sent and received per robot (trial 1)
  data.title = "data " + method + " " + rate + " trial 1";
  data.x_label = "time s";
  data.y_label = "kB";
  const explore::TrialResult& t = trials.front();
  for (std::size_t i = 0; i < t.sent_bytes.size(); ++i) {
    baselines::PlotSeries sent{"robot " + std::to_string(i) + " sent", kColours[(2 * i) % 8], {}, {}};
    baselines::PlotSeries recv{"robot " + std::to_string(i) + " received", kColours[(2 * i + 1) % 8], {}, {}};
    for (std::size_t s = 0; s < t.coverage.size(); ++s) {
      sent.x.push_back(t.coverage[s].time);
      sent.y.push_back(t.sent_bytes[i][s] / 1e3);
      recv.x.push_back(t.coverage[s].time);
      recv.y.push_back(t.received_bytes[i][s] / 1e3);
    }
    data.series.push_back(std::move(sent));
    data.series.push_back(std::move(recv));
  }
  baselines::write_line_plot_png(data, dir / ("data_" + method + "_" + rate + ".png"));
}

}  // namespace

int run_explore_bench(const ExploreBenchOptions& options) {
  if (options.mode == "dds" || options.mode == "tc") {
    std::cerr
        << "speleo-bench explore: --mode " << options.mode
        << " runs real speleo-robot processes (DDS flow controllers / Linux tc token-bucket filters) and "
           "is provided by speleo-mission (deploy/mission), not by this command; use --mode fast here\n";
    return 2;
  }
  if (options.mode != "fast") {
    std::cerr << "speleo-bench explore: --mode must be fast, dds or tc (got '" << options.mode << "')\n";
    return 2;
  }
  std::vector<explore::ShareMethod> methods;
  std::vector<Rate> rates;
  try {
    for (const std::string& m : options.methods) methods.push_back(explore::parse_share_method(m));
    for (const std::string& r : options.rates) rates.push_back(parse_rate(r));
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
    for (const Rate& rate : rates) {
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
        const std::string csv = csv_name(mname, rate.key, k + 1);
        io::write_file_atomic(options.output / "trials" / csv, trial_csv(r));
        trial_list.push_back(trial_json(r, o.seed, csv));
        char what[96];
        std::snprintf(what, sizeof what, "%s %s #%d: %.1f%% in %.0f s CPU", mname.c_str(), rate.key.c_str(),
                      k + 1, 100.0 * r.coverage.back().coverage, r.cpu_s);
        bar.step(what);
      }
      nlohmann::json levels = nlohmann::json::object(), reached = nlohmann::json::object();
      for (std::size_t l = 0; l < 4; ++l) {
        std::vector<std::optional<double>> times;
        for (const auto& t : trials) times.push_back(explore::time_to_reach(t.coverage, kLevels[l]));
        const explore::LevelSummary s = explore::summarise(times, options.duration_s);
        levels[kLevelKeys[l]] = {{"mean", s.mean},
                                 {"ci95", s.ci95 ? nlohmann::json(*s.ci95) : nlohmann::json(nullptr)}};
        reached[kLevelKeys[l]] = s.reached;
      }
      ttc[mname][rate.key] = levels;
      configs.push_back({{"method", mname},
                         {"rate", rate.key},
                         {"rate_bytes_per_second", std::isfinite(rate.bytes_per_second)
                                                       ? nlohmann::json(rate.bytes_per_second)
                                                       : nlohmann::json("unlimited")},
                         {"trials_reaching_level", reached},
                         {"trials", trial_list}});
      write_plots(options.output / "plots", mname, rate.key, trials, means);
    }
  }
  baselines::LinePlot all;
  all.title = "mean coverage";
  all.x_label = "time s";
  all.y_label = "coverage %";
  all.series = means;
  baselines::write_line_plot_png(all, options.output / "plots" / "coverage_mean.png");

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
