// speleo-plan-bench: one exploration planning cycle (MCTS + CSQMI, speleo/planning) on a realistic local
// grid, beside baselines in the same process: CSQMI without truncation, without redundant-beam skipping,
// and exhaustive search at depth 2. Thread CPU time (CLOCK_THREAD_CPUTIME_ID), one core.
//
// The grid: the robot agent's default local grid (40 x 40 x 12 m at 0.2 m) filled as a robot fills it,
// from noisy 320x240 depth frames of the simulator's procedural cave, rendered along the main tunnel's
// centreline up to the planning location, looking ahead (plus a glance either side at the end).
// Each planner first runs one untimed 20-iteration cycle (steady state: a robot keeps its planner).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "speleo/io/atomic_file.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/mcts_planner.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/procedural_cave.hpp"
#include "speleo/sim/ray_scene.hpp"

namespace {

using speleo::occupancy::OccupancyGrid;
using speleo::planning::FlatState;
using speleo::planning::MctsPlanner;
using speleo::planning::Plan;
using speleo::planning::PlannerOptions;

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Options {
  std::vector<int> locations = {6, 12, 18};  // main-tunnel centreline nodes (2 m apart)
  int seeds = 5;
  std::size_t budget = 0;  // 0: the planner's default
  double resolution = 0.2;
  std::vector<double> size_m = {40.0, 40.0, 12.0};
  std::uint64_t cave_seed = 7;
  bool skip_exhaustive = false;
  std::vector<std::string> only;  // configuration names to run (empty: all)
  std::string output;
};

double yaw_towards(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(b.y() - a.y(), b.x() - a.x());
}

/// The local grid at centreline node @p k after flying the centreline from node 0.
OccupancyGrid build_grid(const speleo::sim::World& world, const speleo::sim::DepthCamera& camera, int k,
                         const Options& o) {
  speleo::occupancy::OccupancyGridOptions g;
  g.resolution = o.resolution;
  for (int i = 0; i < 3; ++i) g.dims[i] = static_cast<std::uint32_t>(std::lround(o.size_m[i] / o.resolution));
  g.centre = world.interior_points[k];
  OccupancyGrid grid(g);
  const speleo::sensors::PinholeCamera pinhole(camera.intrinsics());
  speleo::occupancy::InsertOptions insert;
  insert.max_range = 10.0;
  std::uint64_t frame = 0;
  const auto shoot = [&](const Eigen::Vector3d& p, double yaw) {
    const speleo::geometry::Pose body = speleo::geometry::Pose::from_xyz_rpy(p.x(), p.y(), p.z(), 0, 0, yaw);
    const speleo::geometry::Pose optical = speleo::sim::DepthCamera::optical_pose(body);
    const speleo::sensors::PointCloud local = pinhole.to_points(camera.render(body, frame++));
    std::vector<Eigen::Vector3f> points;
    points.reserve(local.size());
    for (const Eigen::Vector3f& q : local) points.push_back(optical.apply(q.cast<double>()).cast<float>());
    (void)grid.insert_points(p.cast<float>(), points, insert);
  };
  const auto& c = world.interior_points;
  for (int j = 0; j <= k; ++j) shoot(c[j], yaw_towards(c[j], c[j + 1]));
  const double yaw = yaw_towards(c[k], c[k + 1]);
  shoot(c[k], yaw + 0.6);
  shoot(c[k], yaw - 0.6);
  return grid;
}

struct Config {
  std::string name;
  PlannerOptions options;
  int exhaustive_depth = 0;  // > 0: exhaustive_plan at this depth
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"speleo-plan-bench: one MCTS + CSQMI planning cycle beside its baselines (thread CPU time)"};
  Options o;
  app.add_option("--locations", o.locations, "main-tunnel centreline nodes to plan at")->expected(1, -1);
  app.add_option("--seeds", o.seeds, "planning seeds 1..N per location")->check(CLI::Range(1, 1000));
  app.add_option("--budget", o.budget, "MCTS iterations (0: the planner's default)");
  app.add_option("--resolution", o.resolution, "grid voxel edge, m")->check(CLI::Range(0.05, 1.0));
  app.add_option("--size", o.size_m, "grid size x y z, m")->expected(3);
  app.add_option("--cave-seed", o.cave_seed, "procedural cave seed");
  app.add_flag("--skip-exhaustive", o.skip_exhaustive, "no exhaustive depth-2 baseline");
  app.add_option("--only", o.only, "run only these configurations (mcts first for the ratios)")
      ->expected(1, -1);
  app.add_option("--output", o.output, "write the JSON results here");
  CLI11_PARSE(app, argc, argv);
  try {
    speleo::sim::ProceduralCaveOptions cave;
    cave.seed = o.cave_seed;
    const speleo::sim::World world = speleo::sim::generate_cave(cave);
    const speleo::sim::RayScene scene(world.mesh);
    speleo::sim::DepthCameraOptions cam;
    cam.noise.enabled = true;
    const speleo::sim::DepthCamera camera(scene, cam);
    for (int k : o.locations) {
      if (k < 0 || k + 1 >= static_cast<int>(world.interior_points.size())) {
        throw std::invalid_argument("--locations: node " + std::to_string(k) + " is not on the centreline");
      }
    }

    std::vector<Config> configs;
    PlannerOptions base;
    if (o.budget > 0) base.budget = o.budget;
    configs.push_back({"mcts", base, 0});
    Config no_trunc{"mcts_no_truncation", base, 0};
    no_trunc.options.information.truncation_sigmas = 0.0;
    configs.push_back(no_trunc);
    Config no_skip{"mcts_no_redundancy_skip", base, 0};
    no_skip.options.information.redundant_fraction = 2.0;
    configs.push_back(no_skip);
    if (!o.skip_exhaustive) configs.push_back({"exhaustive_depth2", base, 2});
    if (!o.only.empty()) {
      std::erase_if(configs, [&](const Config& c) {
        return std::find(o.only.begin(), o.only.end(), c.name) == o.only.end();
      });
      if (configs.empty()) throw std::invalid_argument("--only: no such configuration");
    }

    nlohmann::json results = nlohmann::json::array();
    std::vector<std::vector<double>> times(configs.size());
    std::vector<std::vector<double>> rewards(configs.size());
    for (int k : o.locations) {
      const OccupancyGrid grid = build_grid(world, camera, k, o);
      const auto counts = grid.counts();
      FlatState state;
      state.position = world.interior_points[k];
      state.yaw = yaw_towards(world.interior_points[k], world.interior_points[k + 1]);
      for (std::size_t c = 0; c < configs.size(); ++c) {
        MctsPlanner planner(configs[c].options);
        // One untimed warm-up cycle: a robot keeps its planner, whose scratch (a stamp per voxel) is then
        // already paged in.
        (void)planner.plan(grid, state, 20, 0);
        const int runs = configs[c].exhaustive_depth > 0 ? 1 : o.seeds;
        for (int seed = 1; seed <= runs; ++seed) {
          const double t0 = thread_cpu_seconds();
          const Plan plan = configs[c].exhaustive_depth > 0
                                ? planner.exhaustive_plan(grid, state, configs[c].exhaustive_depth)
                                : planner.plan(grid, state, 0, static_cast<std::uint64_t>(seed));
          const double dt = thread_cpu_seconds() - t0;
          times[c].push_back(dt);
          rewards[c].push_back(plan.reward);
          results.push_back({{"config", configs[c].name},
                             {"location", k},
                             {"seed", seed},
                             {"cpu_s", dt},
                             {"safe", plan.safe},
                             {"reward_nats", plan.reward},
                             {"actions", plan.actions},
                             {"iterations", plan.stats.iterations},
                             {"nodes", plan.stats.nodes},
                             {"rollout_steps", plan.stats.rollout_steps},
                             {"rejected_collision", plan.stats.rejected_collision},
                             {"rejected_unavailable", plan.stats.rejected_unavailable},
                             {"beams_evaluated", plan.stats.information.beams_evaluated},
                             {"beams_skipped", plan.stats.information.beams_skipped},
                             {"cells", plan.stats.information.cells},
                             {"grid_unknown", counts[0]},
                             {"grid_free", counts[1]},
                             {"grid_occupied", counts[2]}});
          std::fprintf(stderr, "%-24s node %2d seed %d: %7.1f ms  reward %7.2f  nodes %4zu  safe %d\n",
                       configs[c].name.c_str(), k, seed, 1e3 * dt, plan.reward, plan.stats.nodes,
                       plan.safe ? 1 : 0);
        }
      }
    }
    nlohmann::json summary = nlohmann::json::object();
    const double base_median = median(times[0]);
    std::printf(
        "| configuration | median cycle (ms, CPU) | max (ms) | ratio to mcts | mean reward (nats) |\n");
    std::printf("|---|---|---|---|---|\n");
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const double m = median(times[c]);
      double mean_reward = 0.0;
      for (double r : rewards[c]) mean_reward += r / static_cast<double>(rewards[c].size());
      const double mx = *std::max_element(times[c].begin(), times[c].end());
      std::printf("| %s | %.1f | %.1f | %.2f | %.2f |\n", configs[c].name.c_str(), 1e3 * m, 1e3 * mx,
                  m / base_median, mean_reward);
      summary[configs[c].name] = {{"median_cpu_ms", 1e3 * m},
                                  {"max_cpu_ms", 1e3 * mx},
                                  {"ratio_to_mcts", m / base_median},
                                  {"mean_reward_nats", mean_reward},
                                  {"runs", times[c].size()}};
    }
    const nlohmann::json out = {
        {"benchmark", "speleo-plan-bench"},
        {"budget", configs[0].options.budget},
        {"depth", configs[0].options.depth()},
        {"actions", speleo::planning::PrimitiveLibrary(base.library, base.limits).size()},
        {"beams_per_pose", speleo::planning::DepthSensorModel{}.beam_directions().size()},
        {"resolution_m", o.resolution},
        {"size_m", o.size_m},
        {"cave_seed", o.cave_seed},
        {"summary", summary},
        {"runs", results}};
    if (!o.output.empty()) speleo::io::write_file_atomic(o.output, out.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "speleo-plan-bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
