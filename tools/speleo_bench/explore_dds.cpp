#include "explore_dds.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "explore_dds_scoring.hpp"
#include "explore_output.hpp"
#include "json_file.hpp"
#include "machine_info.hpp"
#include "speleo/explore/coverage_log_yaml.hpp"
#include "speleo/explore/exploration_team.hpp"
#include "speleo/explore/ground_contact.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/mission/mission_options.hpp"
#include "speleo/mission/mission_runner.hpp"

#ifndef SPELEO_ROBOT_EXECUTABLE
#define SPELEO_ROBOT_EXECUTABLE "speleo-robot"
#endif
#ifndef SPELEO_NETNS_SCRIPT
#define SPELEO_NETNS_SCRIPT "deploy/netns/speleo-netns.sh"
#endif
#ifndef SPELEO_MOTHERSHIP_EXECUTABLE
#define SPELEO_MOTHERSHIP_EXECUTABLE "speleo-mothership"
#endif

namespace speleo::bench {
namespace {

using nlohmann::json;

/// SIGINT / SIGTERM: the running mission is stopped (its processes told to stop, as speleo-mission does) and
/// no further trial starts; what was scored is written.
std::atomic<bool> g_stop{false};
void on_stop_signal(int) {
  g_stop = true;
}

/// --mode tc: the share of the tbf rate given to each robot's map flow controller. What shares the link
/// outside it, for 2 robots at 0.25 Mbit/s (each sample unicast to the peer and the mothership): the map
/// writer's 96 B heartbeats at 10 Hz (15 kbit/s), odometry at 10 Hz (~27 kbit/s), trajectories at 1 Hz
/// (~18 kbit/s), status, acknowledgements of the peer's map and discovery (~17 kbit/s): about 77 kbit/s,
/// 0.31 of the link. At 0.8 (0.4 per destination) the robot's egress needed ~277 kbit/s of its 250: the
/// tbf's 2 s queue filled, acknowledgements and repairs waited behind it, and two OG trials of four never
/// drained (plans and odometry 2 s late, 2026-12-21). At 0.6 the link carries ~227 kbit/s, 0.91 of it.
constexpr double kTcMapShare = 0.6;
/// --mode tc: the namespaces' veth MTU (deploy/netns/speleo-netns.sh leaves Linux's 1500).
constexpr std::uint32_t kTcMtuBytes = 1500;

/// --mode tc: one network namespace per process (deploy/netns/speleo-netns.sh), each robot's link shaped by
/// tc tbf at the rate in both directions, discovery through a Fast DDS discovery server in the bridge's.
struct TcLab {
  std::filesystem::path script;
  std::string prefix, subnet;
};

/// Runs @p argv (each argument single-quoted for the shell), its output appended to @p log; the exit code.
int run_logged(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  std::string command;
  for (const std::string& a : argv) {
    std::string q = "'";
    for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    command += q + "' ";
  }
  command += ">> '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

/// speleo-netns.sh up for one trial, down when it goes out of scope.
class TcNetwork {
 public:
  TcNetwork(const TcLab& lab, std::size_t robots, const ExploreRate& rate, const std::filesystem::path& log)
      : lab_(lab), log_(log) {
    std::vector<std::string> argv = {lab.script.string(), "up", lab.prefix, lab.subnet};
    std::string shaped;  // ":<kbit/s>kbit", the host spec's RATE; none for unlimited
    if (std::isfinite(rate.bytes_per_second)) {
      shaped += ':';
      shaped += std::to_string(std::max(1L, std::lround(rate.bytes_per_second * 8.0 / 1000.0)));
      shaped += "kbit";
    }
    for (std::size_t i = 0; i < robots; ++i)
      argv.push_back("robot" + std::to_string(i + 1) + ":" + std::to_string(11 + i) + shaped);
    argv.push_back("mothership:20");
    if (run_logged(argv, log_) != 0) {
      (void)run_logged({lab.script.string(), "down", lab.prefix}, log_);
      throw std::runtime_error("speleo-netns.sh up failed (see " + log_.string() + ")");
    }
  }
  ~TcNetwork() { (void)run_logged({lab_.script.string(), "down", lab_.prefix}, log_); }
  TcNetwork(const TcNetwork&) = delete;
  TcNetwork& operator=(const TcNetwork&) = delete;

 private:
  TcLab lab_;
  std::filesystem::path log_;
};

/// Robot i's start as the fast mode places it (exploration_team.cpp): x y z yaw in the world (= mission)
/// frame.
std::array<double, 4> start_of(const explore::ExplorationWorld& w, std::size_t robots, std::size_t i) {
  const auto& nodes = w.world.interior_points;
  const explore::TeamOptions defaults;
  const std::size_t k = 1 + (robots - 1 - i) * static_cast<std::size_t>(defaults.start_spacing_nodes);
  if (nodes.size() < k + 2) throw std::invalid_argument("--robots: the world has too few centreline nodes");
  const double yaw = std::atan2(nodes[k + 1].y() - nodes[k].y(), nodes[k + 1].x() - nodes[k].x());
  return {nodes[k].x(), nodes[k].y(), nodes[k].z(), yaw};
}

std::string mission_yaml(const ExploreBenchOptions& o, const explore::ExplorationWorld& w,
                         const std::string& method, const ExploreRate& rate, std::uint64_t seed,
                         const std::string& name, const TcLab* tc) {
  std::ostringstream y;
  y.precision(17);
  y << "# written by speleo-bench explore --mode " << o.mode << " (tools/speleo_bench/explore_dds.hpp)\n"
    << "mission: " << name << "\n"
    << "seed: " << seed << "\n"  // the robots' camera noise and EM, as the planner's, vary per trial
    << "duration_s: " << o.duration_s / o.time_scale + o.margin_s << "\n"
    << "stop_when_settled: true\nstop_timeout_s: 10\n"
    << "world: \"" << o.world << "\"\n"
    << "dds: {domain_id: " << o.domain_id << ", transport: udp";
  if (tc != nullptr) {  // every process in its namespace; the links shaped by tc, no flow controller
    y << ", discovery: {server: \"" << tc->subnet << ".1:11811\", server_id: 0}}\nhosts:\n"
      << "  discovery: {address: " << tc->subnet << ".1, netns: " << tc->prefix << "-br}\n"
      << "  mothership: {address: " << tc->subnet << ".20, netns: " << tc->prefix << "-mothership}\n";
    for (std::size_t i = 0; i < o.robots; ++i)
      y << "  robot" << i + 1 << ": {address: " << tc->subnet << "." << 11 + i << ", netns: " << tc->prefix
        << "-robot" << i + 1 << "}\n";
  } else {
    y << "}\n";
  }
  if (std::isfinite(rate.bytes_per_second)) {
    // tc: the map traffic paced below the tbf (kTcMapShare of it), as the multi-host chain mission does:
    // odometry, status, trajectories, heartbeats and acknowledgements share the link outside the controller.
    // Fast DDS's flow controller charges a datagram once however many readers it goes to, and every map
    // sample goes to each peer and the mothership (unicast, `robots` copies), so the controller gets the
    // share divided by that many.
    const double share = tc != nullptr ? kTcMapShare / static_cast<double>(o.robots) : 1.0;
    const auto per_100ms =
        static_cast<std::uint32_t>(std::max(64.0, std::round(share * rate.bytes_per_second / 10.0)));
    // tc: datagrams capped at the veths' 1500-byte MTU (kTcMtuBytes), so no UDP datagram is cut into IP
    // fragments, of which the tbf would drop one and lose the whole datagram (OG's 56 kB chunks then never
    // got through), and the budget holds on the link's own bytes.
    y << "link_budget: {bytes_per_period: " << per_100ms << ", period_ms: 100";
    if (tc != nullptr) y << ", mtu_bytes: " << kTcMtuBytes;
    y << "}\n";
  }
  explore::CoverageLogOptions log;
  log.lattice = explore::CoverageLattice::of(w.truth);
  log.point_stride = explore::TeamOptions().pixel_stride * explore::TeamOptions().pixel_stride;
  y << "method: " << method << "\n"
    << "baseline: {resolution: 0.2"
    << (method == "og" && std::isfinite(rate.bytes_per_second)
            ? ", queue_limit_s: " + std::to_string(explore::TeamOptions().og_queue_seconds)
            : std::string())
    << "}\n"
    << "gmm: {components: 100, max_iterations: 30}\nkeyframes: {lambda: 0.6}\n"
    << "grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0, record_own_only: false}\n"
    << "camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}\n"
    << "coverage_log: " << explore::coverage_log_yaml(log) << "\n"
    << "planner: {budget: " << o.budget << "}\nrobots:\n";
  for (std::size_t i = 0; i < o.robots; ++i) {
    const std::array<double, 4> s = start_of(w, o.robots, i);
    y << "  - id: " << i + 1 << "\n"
      << "    start_transform: [" << s[0] << ", " << s[1] << ", " << s[2] << ", 0, 0, " << s[3] << "]\n"
      << "    input: {kind: explore, start: [" << s[0] << ", " << s[1] << ", " << s[2] << ", " << s[3]
      << "], rate_hz: " << o.frame_rate_hz << ", duration_s: " << o.duration_s
      << ", time_scale: " << o.time_scale << "}\n"
      << "    planner: {priority: " << i << ", seed: " << seed * 100 + i << "}\n";
  }
  return y.str();
}

/// Prints a line every 10 s while a mission runs: wall time and each robot's frames so far.
class TrialProgress {
 public:
  TrialProgress(std::string name, std::filesystem::path robots_dir, std::size_t robots, double limit_s,
                bool on)
      : name_(std::move(name)), dir_(std::move(robots_dir)), robots_(robots), limit_s_(limit_s) {
    if (on) thread_ = std::thread([this] { run(); });
  }
  ~TrialProgress() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_lock lock(mutex_);
    while (!wake_.wait_for(lock, std::chrono::seconds(10), [this] { return stop_; })) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::string line = name_ + ": " + std::to_string(static_cast<int>(s)) + " s of at most " +
                         std::to_string(static_cast<int>(limit_s_)) + " s;";
      for (std::size_t i = 0; i < robots_; ++i) {
        json st;
        try {  // the robot rewrites it atomically once a second; absent before it starts
          st = json::parse(io::read_file(dir_ / std::to_string(i + 1) / "stats.json"), nullptr, false);
        } catch (const std::exception&) {
          st = nullptr;
        }
        line += " robot " + std::to_string(i + 1) + ": " +
                std::to_string(st.is_object() ? st.value("frames", 0) : 0) + " frames";
      }
      std::fprintf(stderr, "%s\n", line.c_str());
    }
  }
  std::string name_;
  std::filesystem::path dir_;
  std::size_t robots_;
  double limit_s_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace

int run_explore_dds(const ExploreBenchOptions& options) {
  std::vector<ExploreRate> rates;
  std::optional<TcLab> tc;
  try {
    if (options.mode == "tc") {
      tc = TcLab{
          options.netns_script.empty() ? std::filesystem::path(SPELEO_NETNS_SCRIPT) : options.netns_script,
          options.netns_prefix, options.netns_subnet};
      bool prefix_ok = !tc->prefix.empty() && tc->prefix.size() <= 8;
      for (char c : tc->prefix) prefix_ok = prefix_ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'));
      if (!prefix_ok) throw std::invalid_argument("--netns-prefix: 1-8 lower-case letters or digits");
      int octets = 0;
      std::stringstream parts(tc->subnet);
      for (std::string octet; std::getline(parts, octet, '.'); ++octets) {
        if (octet.empty() || octet.size() > 3 || octet.find_first_not_of("0123456789") != std::string::npos ||
            std::stoi(octet) > 255)
          octets = 99;
      }
      if (octets != 3 || tc->subnet.back() == '.')
        throw std::invalid_argument("--netns-subnet: three octets, e.g. 10.77.171");
      if (options.robots > 9) throw std::invalid_argument("--robots: at most 9 in --mode tc");
    }
    for (const std::string& m : options.methods) (void)explore::parse_share_method(m);
    for (const std::string& r : options.rates) rates.push_back(parse_explore_rate(r));
    if (!(options.time_scale >= 0.01 && options.time_scale <= 10.0))
      throw std::invalid_argument("--time-scale: must be in [0.01, 10]");
    if (!(options.margin_s >= 0.0 && options.margin_s <= 3600.0))
      throw std::invalid_argument("--margin: must be in [0, 3600] s");
    if (options.domain_id > 232) throw std::invalid_argument("--domain: must be in [0, 232]");
  } catch (const std::invalid_argument& e) {
    std::cerr << "speleo-bench explore: " << e.what() << "\n";
    return 2;
  }
  if (options.output.empty()) throw std::invalid_argument("--output is required");
  mission::RunOptions run_base;
  run_base.robot_executable =
      options.robot_executable.empty() ? SPELEO_ROBOT_EXECUTABLE : options.robot_executable.string();
  run_base.mothership_executable = options.mothership_executable.empty()
                                       ? SPELEO_MOTHERSHIP_EXECUTABLE
                                       : options.mothership_executable.string();
  for (const auto& [flag, exe] :
       {std::pair<std::string, std::filesystem::path>{"--robot-bin", run_base.robot_executable},
        {"--mothership-bin", run_base.mothership_executable}}) {
    if (!std::filesystem::exists(exe)) {
      std::cerr << "speleo-bench explore: " << flag << ": " << exe.string() << " does not exist\n";
      return 2;
    }
  }
  if (tc) {  // namespaces and tc need root (CAP_NET_ADMIN): say so before any trial
    const int check = run_logged({tc->script.string(), "check"}, "/dev/null");
    if (check != 0) {
      std::cerr << "speleo-bench explore: --mode tc: " << tc->script.string() << " check failed (exit "
                << check << "): network namespaces and tc need root / CAP_NET_ADMIN here\n";
      return check == 77 ? 77 : 2;
    }
  }
  const std::filesystem::path output = std::filesystem::absolute(options.output);
  std::filesystem::create_directories(output / "trials");
  std::filesystem::create_directories(output / "plots");
  if (!options.quiet) std::fprintf(stderr, "loading %s and its ground truth...\n", options.world.c_str());
  const explore::ExplorationWorld world =
      explore::ExplorationWorld::load(options.world, options.truth_resolution_m);

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  json ttc = json::object(), configs = json::array();
  std::vector<baselines::PlotSeries> means;
  int failures = 0, unscored = 0;  // missions that failed; trials left out of the statistics
  const double limit_s = options.duration_s / options.time_scale + options.margin_s;
  for (const std::string& method : options.methods) {
    for (const ExploreRate& rate : rates) {
      std::vector<explore::TrialResult> trials;
      json trial_list = json::array();
      for (int k = 0; k < options.trials && !g_stop; ++k) {
        const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(k);
        const std::string name = method + "_" + rate.key + "_trial" + std::to_string(k + 1);
        const std::filesystem::path dir = output / "runs" / name;
        std::filesystem::remove_all(dir);  // a robot restarted on an old folder would replay its outbox
        std::filesystem::create_directories(dir);
        io::write_file_atomic(dir / "mission.yaml", mission_yaml(options, world, method, rate, seed,
                                                                 "explore-" + name, tc ? &*tc : nullptr));
        const mission::MissionOptions m = mission::load_mission(dir / "mission.yaml");
        mission::RunOptions run = run_base;
        run.output_dir = dir / "run";
        std::ostringstream log;
        run.log = &log;
        if (!options.quiet)
          std::fprintf(stderr, "%s: %zu robots exploring %.0f team s (at most %.0f wall s)...\n",
                       name.c_str(), options.robots, options.duration_s, limit_s);
        mission::MissionOutcome outcome;
        {
          std::optional<TcNetwork> network;
          if (tc) network.emplace(*tc, options.robots, rate, dir / "netns.log");
          TrialProgress progress(name, run.output_dir / "robots", options.robots, limit_s, !options.quiet);
          outcome = mission::run_mission(m, run, g_stop);
        }
        io::write_file_atomic(dir / "mission.log", log.str());
        failures += outcome.ok() ? 0 : 1;
        std::optional<Scored> scoring;
        std::string problem;
        try {  // a robot that was killed leaves no logs: this trial is left out, the sweep goes on
          std::vector<RobotLogs> logs;
          for (const mission::MissionRobot& r : m.robots)
            logs.push_back(read_robot(run.output_dir / "robots" / std::to_string(r.id), r.id));
          scoring = score(world, logs, options, run.output_dir);
        } catch (const std::exception& e) {
          problem = e.what();
        }
        if (!scoring) {
          ++unscored;
          trial_list.push_back({{"seed", seed},
                                {"run", "runs/" + name},
                                {"mission_ok", outcome.ok()},
                                {"stop_reason", outcome.stop_reason},
                                {"wall_s", outcome.wall_s},
                                {"scored", false},
                                {"problem", problem}});
          std::fprintf(stderr, "%s: not scored (left out of the statistics): %s\n", name.c_str(),
                       problem.c_str());
          continue;
        }
        const Scored& scored = *scoring;
        trials.push_back(scored.result);
        const explore::TrialResult& t = trials.back();
        const std::string csv = trial_csv_name(method, rate.key, k + 1);
        io::write_file_atomic(output / "trials" / csv, trial_csv(t));
        trial_list.push_back(
            {{"seed", seed},
             {"scored", true},
             {"csv", "trials/" + csv},
             {"run", "runs/" + name},
             {"mission_ok", outcome.ok()},
             {"stop_reason", outcome.stop_reason},
             {"all_settled", outcome.all_settled},
             {"wall_s", outcome.wall_s},
             {"team_time_zero_s", scored.t0},
             {"final_coverage", t.coverage.back().coverage},
             {"time_to_coverage_s", trial_levels_json(t)},
             {"cave_collisions", t.cave_collisions},
             {"robot_collisions", t.robot_collisions},
             {"cylinder_violations", t.cylinder_violations},
             {"min_robot_distance_m", std::isfinite(t.min_robot_distance_m) ? t.min_robot_distance_m : -1.0},
             {"mothership_bytes_received", mothership_bytes(run.output_dir, method)},
             {"robots", scored.robots}});
        if (!options.quiet)
          std::fprintf(
              stderr,
              "%s: %.1f%% coverage after %.0f team s, %zu cave / %zu robot collisions; mission %s (%s, "
              "%.0f wall s)\n",
              name.c_str(), 100.0 * t.coverage.back().coverage, options.duration_s, t.cave_collisions,
              t.robot_collisions, outcome.ok() ? "ok" : "FAILED", outcome.stop_reason.c_str(),
              outcome.wall_s);
      }
      if (trials.empty()) {  // no trial of this configuration could be scored
        ttc[method][rate.key] = nullptr;
        configs.push_back({{"method", method}, {"rate", rate.key}, {"trials", trial_list}});
        continue;
      }
      const LevelsJson sum = summarise_levels(trials, options.duration_s);
      ttc[method][rate.key] = sum.levels;
      configs.push_back(
          {{"method", method},
           {"rate", rate.key},
           {"rate_bytes_per_second",
            std::isfinite(rate.bytes_per_second) ? json(rate.bytes_per_second) : json("unlimited")},
           {"trials_reaching_level", sum.reached},
           {"trials", trial_list}});
      write_explore_plots(output / "plots", method, rate.key, trials, means);
    }
  }
  if (!means.empty()) write_mean_plot(output / "plots", means);
  const MachineInfo machine = machine_info();
  const json summary = {
      {"benchmark", "speleo-bench explore"},
      {"mode", options.mode},
      {"link", tc ? json{{"enforced_by",
                          "tc tbf on each robot's veth, both directions (deploy/netns/speleo-netns.sh)"},
                         {"netns_prefix", tc->prefix},
                         {"subnet", tc->subnet}}
                  : json{{"enforced_by", "each robot's Fast DDS flow controller (link_budget)"}}},
      {"world", options.world},
      {"robots", options.robots},
      {"trials", options.trials},
      {"duration_s", options.duration_s},
      {"time_scale", options.time_scale},
      {"margin_s", options.margin_s},
      {"seed", options.seed},
      {"planner_budget", options.budget},
      {"frame_rate_hz", options.frame_rate_hz},
      {"truth_resolution_m", options.truth_resolution_m},
      {"domain_id", options.domain_id},
      {"coverage_targets",
       world.truth.count(sim::VoxelState::free) + world.truth.count(sim::VoxelState::occupied)},
      {"scoring",
       "each robot's own rays (coverage_frames.csv, observed_voxels.csv) against the ground truth, a voxel "
       "from "
       "the team time its frame was recorded; team time 0 is the earliest robot's first frame"},
      {"unreached_counted_as",
       "a trial that never reaches a level counts at the trial's duration (a lower bound); "
       "trials_reaching_level says how many did"},
      {"machine",
       {{"cpu", machine.cpu},
        {"cores", machine.cores},
        {"compiler", machine.compiler},
        {"date_utc", machine.date_utc}}},
      {"configurations", configs}};
  io::write_file_atomic(output / "time_to_coverage.json", ttc.dump(2) + "\n");
  io::write_file_atomic(output / "summary.json", summary.dump(2) + "\n");
  std::printf("%s\n", ttc.dump(2).c_str());
  if (g_stop) {
    std::fprintf(stderr, "speleo-bench explore: interrupted; the trials run so far are in %s\n",
                 output.string().c_str());
    return 130;
  }
  if (unscored > 0)
    std::fprintf(stderr, "speleo-bench explore: %d trial(s) could not be scored (summary.json: problem)\n",
                 unscored);
  if (failures > 0) {
    std::fprintf(stderr, "speleo-bench explore: %d mission(s) failed (see summary.json and runs/)\n",
                 failures);
    return 1;
  }
  return 0;
}

}  // namespace speleo::bench
