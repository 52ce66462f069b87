/// @file bench_main.cpp
/// @brief speleo-mothership-bench: the mothership core's numbers for docs/benchmarks.md.
///
///   speleo-mothership-bench fuse [--robots 16] [--keyframes 250] [--components 100] [--batch 20]
///       [--offered-rate 3000] [--journal-dir DIR] [--output FILE.json]
///     fusion throughput of 16 robots' K = 100 keyframes through FusionCore, thread CPU time and wall time
///     per 1,000-keyframe window, all runs in one process: no reduction and no journal (baseline); reduction;
///     reduction + journal on a disk file with group commit (one fdatasync per --batch keyframes); the same
///     with keyframes arriving at --offered-rate, each batch all that arrived (as the service's fusion
///     thread); and one fdatasync per keyframe (the old way). Memory per 1,000 keyframes.
///   speleo-mothership-bench fidelity --journal DIR/mothership/journal.sgj --world SPEC [--resolution 0.1]
///     [--divergence 0.02,0.05,0.1] [--output FILE.json]
///     occupancy F1 against the simulator's ground truth of: the union of the robots' own maps (each robot's
///     keyframes alone, unreduced), the fused unreduced map, and the fused map reduced at each divergence.

#include <time.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "speleo/baselines/fidelity.hpp"
#include "speleo/mothership/fusion_core.hpp"
#include "speleo/mothership/journal.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/world.hpp"

namespace sm = speleo::mothership;
using speleo::geometry::Pose;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

/// Robot r's keyframe k in a 2.5 m radius tunnel along x: K flat Gaussians on the wall 0.5..4.5 m ahead of
/// the robot (which advances 0.5 m per keyframe, so consecutive keyframes overlap by ~85 %; robots start 12.5
/// m apart and fly 125 m, so they cover each other's ground), in the robot's own map frame.
speleo::gmm::KeyframeGmm tunnel_keyframe(std::mt19937_64& rng, const Pose& start, double x, int k) {
  std::uniform_real_distribution<double> ux(0.5, 4.5), ut(0.0, 2.0 * M_PI);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<speleo::gmm::Gaussian> gs;
  for (int i = 0; i < k; ++i) {
    const double t = ut(rng), cx = x + ux(rng);
    const Eigen::Vector3d normal(0.0, std::cos(t), std::sin(t));
    const Eigen::Vector3d tangent(0.0, -std::sin(t), std::cos(t));
    Eigen::Matrix3d r;
    r.col(0) = normal;
    r.col(1) = tangent;
    r.col(2) = Eigen::Vector3d::UnitX();
    const Eigen::Matrix3d cov = r * Eigen::Vector3d(1e-4, 0.02, 0.02).asDiagonal() * r.transpose();
    speleo::gmm::Gaussian g;
    g.weight = 1.0f / static_cast<float>(k);
    g.mean = (Eigen::Vector3d(cx, 0, 0) + (2.5 + noise(rng)) * normal).cast<float>();
    g.cov = cov.cast<float>();
    gs.push_back(g);
  }
  const speleo::gmm::KeyframeGmm mission{speleo::gmm::GaussianMixture(gs, 20000),
                                         Pose::from_xyz_rpy(x, 0, 0, 0, 0, 0)};
  const Pose inv = start.inverse();
  return {mission.mixture.transformed(inv), inv * mission.sensor_pose};
}

struct Workload {
  sm::MothershipOptions options;
  std::vector<sm::IncomingKeyframe> keyframes;
};

Workload make_workload(int robots, int per_robot, int k) {
  Workload w;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> yaw(-3.0, 3.0);
  for (int r = 1; r <= robots; ++r) {
    w.options.robots.push_back(
        {static_cast<std::uint32_t>(r), Pose::from_xyz_rpy(12.5 * r, 1.0, 0.0, 0, 0, yaw(rng))});
  }
  for (int i = 0; i < per_robot; ++i) {  // robots interleaved, as they arrive
    for (int r = 1; r <= robots; ++r) {
      sm::IncomingKeyframe kf;
      kf.robot_id = static_cast<std::uint32_t>(r);
      kf.sequence_number = static_cast<std::uint64_t>(i);
      kf.bytes = 4028;
      kf.keyframe = tunnel_keyframe(rng, w.options.robots[static_cast<std::size_t>(r - 1)].start_transform,
                                    12.5 * r + 0.5 * i, k);
      w.keyframes.push_back(std::move(kf));
    }
  }
  return w;
}

/// One fusion run: how keyframes reach FusionCore and what the journal does.
struct RunSpec {
  bool reduce = true;
  bool journal = false;
  bool fsync = false;
  std::size_t batch = 1;      ///< keyframes per offer_batch (group commit: one fdatasync each)
  double offered_rate = 0.0;  ///< > 0: keyframes arrive at this rate (wall clock); each batch takes all
                              ///< that have arrived (at most max_batch), as the service's fusion thread does
  std::size_t max_batch = 1000;
};

nlohmann::json run_fuse(const Workload& w, const RunSpec& spec, const std::filesystem::path& journal) {
  sm::MothershipOptions o = w.options;
  o.reduction.enabled = spec.reduce;
  o.journal.fsync = spec.fsync;
  if (spec.journal) std::filesystem::remove(journal);
  const double rss0 = rss_mib();
  sm::FusionCore core(o, spec.journal ? journal : std::filesystem::path());
  using Clock = std::chrono::steady_clock;
  std::vector<double> cpu_windows, wall_windows;
  const auto wall0 = Clock::now();
  const double t0 = thread_cpu_s();
  double cpu_mark = t0;
  auto wall_mark = wall0;
  std::size_t done = 0, mark_done = 0, batches = 0, max_backlog = 0;
  const std::size_t n = w.keyframes.size();
  const std::span<const sm::IncomingKeyframe> all(w.keyframes);
  while (done < n) {
    std::size_t take = std::min(spec.batch, n - done);
    if (spec.offered_rate > 0.0) {
      const double since = std::chrono::duration<double>(Clock::now() - wall0).count();
      const auto arrived = std::min(n, static_cast<std::size_t>(since * spec.offered_rate));
      if (arrived <= done) {  // nothing waiting: sleep until the next keyframe arrives
        std::this_thread::sleep_until(
            wall0 + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(static_cast<double>(done + 1) / spec.offered_rate)));
        continue;
      }
      max_backlog = std::max(max_backlog, arrived - done);
      take = std::min(arrived - done, spec.max_batch);
    }
    for (const sm::OfferResult& r : core.offer_batch(all.subspan(done, take))) {
      if (r.outcome != sm::Outcome::kFused) throw std::runtime_error("not fused: " + r.reason);
    }
    ++batches;
    const std::size_t before = done;
    done += take;
    if (done / 1000 != before / 1000 || done == n) {  // a window ends in this batch
      const double cpu_now = thread_cpu_s();
      const auto wall_now = Clock::now();
      const auto kfs = static_cast<double>(done - mark_done);  // ~1,000 (a batch may run past the mark)
      cpu_windows.push_back(kfs / (cpu_now - cpu_mark));
      wall_windows.push_back(kfs / std::chrono::duration<double>(wall_now - wall_mark).count());
      cpu_mark = cpu_now;
      wall_mark = wall_now;
      mark_done = done;
    }
  }
  const double cpu = thread_cpu_s() - t0;
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  const double nd = static_cast<double>(n);
  nlohmann::json out = {
      {"reduction", spec.reduce},
      {"journal", spec.journal},
      {"fsync", spec.fsync},
      {"batch", spec.offered_rate > 0.0 ? nlohmann::json("arrived") : nlohmann::json(spec.batch)},
      {"keyframes", n},
      {"batches", batches},
      {"journal_syncs", core.journal_syncs()},
      {"thread_cpu_s", cpu},
      {"wall_s", wall},
      {"keyframes_per_s_cpu", nd / cpu},
      {"keyframes_per_s_wall", nd / wall},
      {"per_1000_keyframes_per_s_cpu", cpu_windows},
      {"per_1000_keyframes_per_s_wall", wall_windows},
      {"slowest_window_per_s_cpu", *std::min_element(cpu_windows.begin(), cpu_windows.end())},
      {"slowest_window_per_s_wall", *std::min_element(wall_windows.begin(), wall_windows.end())},
      {"components", core.component_count()},
      {"map_bytes", core.memory_bytes()},
      {"map_bytes_per_1000_keyframes", 1000.0 * static_cast<double>(core.memory_bytes()) / nd},
      {"rss_growth_mib", rss_mib() - rss0}};
  if (spec.offered_rate > 0.0) {
    out["offered_keyframes_per_s"] = spec.offered_rate;
    out["max_backlog_keyframes"] = max_backlog;
    out["mean_batch"] = nd / static_cast<double>(batches);
  }
  if (spec.journal) out["journal_file"] = journal.string();
  return out;
}

int fuse(int robots, int per_robot, int k, std::size_t batch, double offered_rate,
         const std::filesystem::path& journal_dir, const std::string& output) {
  const Workload w = make_workload(robots, per_robot, k);
  std::filesystem::create_directories(journal_dir);
  const std::filesystem::path journal = journal_dir / "speleo_mothership_bench.sgj";
  nlohmann::json runs = nlohmann::json::array();
  runs.push_back(run_fuse(w, {.reduce = false}, journal));  // baseline: no reduction, no journal
  runs.push_back(run_fuse(w, {.reduce = true}, journal));
  runs.push_back(run_fuse(w, {.reduce = true, .journal = true, .fsync = true, .batch = batch}, journal));
  runs.push_back(
      run_fuse(w, {.reduce = true, .journal = true, .fsync = true, .offered_rate = offered_rate}, journal));
  runs.push_back(run_fuse(w, {.reduce = true, .journal = true, .fsync = true, .batch = 1}, journal));
  std::filesystem::remove(journal);
  const nlohmann::json out = {{"bench", "mothership fuse"},          {"robots", robots},
                              {"keyframes_per_robot", per_robot},    {"components_per_keyframe", k},
                              {"journal_dir", journal_dir.string()}, {"runs", runs}};
  std::cout << out.dump(2) << std::endl;
  if (!output.empty()) std::ofstream(output) << out.dump(2) << "\n";
  return 0;
}

// ---- fidelity ---------------------------------------------------------------------------------------------

struct Scored {
  speleo::baselines::VoxelSet occupied;
  std::size_t components = 0;
};

speleo::occupancy::OccupancyGrid grid_of(const sm::MapData& map, const sm::OccupancyQuery& q) {
  return sm::occupancy_in_box(map, q);
}

int fidelity(const std::filesystem::path& journal, const std::string& world_spec, double res,
             const std::vector<double>& divergences, std::uint32_t cap, const std::string& output) {
  // Read the journal from a copy (opening it may truncate a torn tail).
  const std::filesystem::path copy = std::filesystem::temp_directory_path() / "speleo_fidelity_copy.sgj";
  std::filesystem::copy_file(journal, copy, std::filesystem::copy_options::overwrite_existing);
  std::vector<sm::JournalRecord> recs;
  {
    sm::Journal j(copy, false, [&](const sm::JournalRecord& r) { recs.push_back(r); });
  }
  std::filesystem::remove(copy);
  if (recs.empty()) throw std::runtime_error(journal.string() + ": no keyframes");
  const auto build = [&](bool reduce, double divergence, std::optional<std::uint32_t> robot) {
    sm::ReductionOptions ro;
    ro.enabled = reduce;
    ro.max_divergence = divergence;
    sm::GlobalMap map(ro);
    for (const sm::JournalRecord& r : recs) {
      if (!robot || r.robot_id == *robot)
        (void)map.add_keyframe(r.robot_id, r.sequence_number, r.stamp_ns, r.keyframe);
    }
    return map;
  };
  const sm::GlobalMap full = build(false, 0.0, std::nullopt);
  const speleo::sim::World world = speleo::sim::load_world(world_spec);
  const speleo::sim::VoxelGrid truth = speleo::sim::occupied_voxels(world.mesh, res);
  sm::OccupancyQuery q;
  const sm::Box box = full.data().bounds();
  q.min = box.min.cast<double>() - Eigen::Vector3d::Constant(1.0);
  q.max = box.max.cast<double>() + Eigen::Vector3d::Constant(1.0);
  q.resolution = res;
  q.max_range = 10.0;
  q.max_points_per_keyframe = cap;
  q.max_voxels = 400'000'000;
  q.lattice_anchor = truth.origin;
  const speleo::occupancy::OccupancyGrid full_grid = grid_of(full.data(), q);
  // Truth: ground-truth occupied voxels next to (26-neighbourhood) or in space the robots observed.
  speleo::baselines::VoxelSet truth_set;
  for (int z = 0; z < truth.size.z(); ++z) {
    for (int y = 0; y < truth.size.y(); ++y) {
      for (int x = 0; x < truth.size.x(); ++x) {
        if (truth.at(x, y, z) != speleo::sim::VoxelState::occupied) continue;
        const Eigen::Vector3d c = truth.centre(x, y, z);
        bool observed = false;
        for (int d = 0; d < 27 && !observed; ++d) {
          const Eigen::Vector3d n = c + res * Eigen::Vector3d(d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1);
          const auto i = full_grid.index_of(n);
          observed = i && full_grid.log_odds(*i) != 0.0f;
        }
        if (observed) truth_set.keys.push_back(speleo::baselines::pack_key(x, y, z));
      }
    }
  }
  truth_set.normalise();
  const auto score = [&](const speleo::baselines::VoxelSet& s) {
    const speleo::baselines::OccupancyScores sc = speleo::baselines::score_occupancy(s, truth_set);
    return nlohmann::json{
        {"f1", sc.f1}, {"precision", sc.precision}, {"recall", sc.recall}, {"occupied", s.size()}};
  };
  std::set<std::uint32_t> robots;
  for (const auto& r : recs) robots.insert(r.robot_id);
  speleo::baselines::VoxelSet uni;
  for (const std::uint32_t r : robots) {
    const sm::GlobalMap own = build(false, 0.0, r);
    const speleo::baselines::VoxelSet s = speleo::baselines::occupied_voxels(grid_of(own.data(), q));
    uni.keys.insert(uni.keys.end(), s.keys.begin(), s.keys.end());
  }
  uni.normalise();
  nlohmann::json out = {{"bench", "mothership fidelity"},
                        {"journal", journal.string()},
                        {"world", world_spec},
                        {"resolution", res},
                        {"keyframes", recs.size()},
                        {"robots", robots.size()},
                        {"truth_voxels", truth_set.size()},
                        {"union_of_robot_maps", score(uni)},
                        {"fused_unreduced", score(speleo::baselines::occupied_voxels(full_grid))}};
  out["fused_unreduced"]["components"] = full.component_count();
  nlohmann::json reduced = nlohmann::json::array();
  for (const double d : divergences) {
    const sm::GlobalMap m = build(true, d, std::nullopt);
    nlohmann::json row = score(speleo::baselines::occupied_voxels(grid_of(m.data(), q)));
    row["max_divergence"] = d;
    row["components"] = m.component_count();
    row["component_ratio"] =
        static_cast<double>(m.component_count()) / static_cast<double>(full.component_count());
    row["f1_minus_union_points"] =
        100.0 * (row["f1"].get<double>() - out["union_of_robot_maps"]["f1"].get<double>());
    reduced.push_back(row);
  }
  out["fused_reduced"] = reduced;
  std::cout << out.dump(2) << std::endl;
  if (!output.empty()) std::ofstream(output) << out.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"speleo-mothership-bench: fusion throughput, memory and fidelity of the mothership core"};
  cli.require_subcommand(1);
  int robots = 16, per_robot = 250, k = 100;
  std::string output, journal, world = "procedural:seed=7";
  double res = 0.1;
  std::vector<double> divergences = {0.02, 0.05, 0.1};
  std::uint32_t cap = 20000;
  auto* f = cli.add_subcommand("fuse", "fusion throughput and memory");
  f->add_option("--robots", robots);
  f->add_option("--keyframes", per_robot, "keyframes per robot");
  f->add_option("--components", k);
  std::size_t batch = 20;
  double offered_rate = 3000.0;
  std::string journal_dir = std::filesystem::temp_directory_path().string();
  f->add_option("--batch", batch, "keyframes per group commit (20: what arrives in 10 ms at 2,000/s)")
      ->capture_default_str();
  f->add_option("--offered-rate", offered_rate, "arrival rate of the paced run, keyframes/s")
      ->capture_default_str();
  f->add_option("--journal-dir", journal_dir, "folder of the journal file (a real disk)")
      ->capture_default_str();
  f->add_option("--output", output);
  auto* d = cli.add_subcommand("fidelity", "occupancy F1 of fused maps against ground truth");
  d->add_option("--journal", journal)->required();
  d->add_option("--world", world);
  d->add_option("--resolution", res);
  d->add_option("--divergence", divergences)->delimiter(',');
  d->add_option("--max-points-per-keyframe", cap);
  d->add_option("--output", output);
  CLI11_PARSE(cli, argc, argv);
  try {
    if (*f) return fuse(robots, per_robot, k, batch, offered_rate, journal_dir, output);
    return fidelity(journal, world, res, divergences, cap, output);
  } catch (const std::exception& e) {
    std::cerr << "speleo-mothership-bench: " << e.what() << std::endl;
    return 2;
  }
}
