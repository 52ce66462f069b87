/// @file explore_dds_test.cpp
/// @brief `speleo-bench explore --mode dds` end to end (issue 8 item 5; label explore, domains 181-184): one
/// trial of two real exploring speleo-robot processes and a speleo-mothership over Fast DDS, GMM at 0.25
/// Mbit/s per robot and OG without a limit (and, with --mode tc where network namespaces can be made, GMM
/// behind 0.25 Mbit/s tc tbf links: domain 183, namespaces spl171-*), each checked against oracles computed
/// here, not by the bench (and domain 184: trials that cannot be scored are left out and reported):
/// - the ground truth built here (same world, same resolution) has the lattice the robots recorded on;
/// - the team's coverage curve recomputed from the robots' own logs (coverage_frames.csv,
///   observed_voxels.csv: a voxel from the team time its frame was recorded, not before the time the frame
///   shows) against that ground truth
///   equals the trial CSV's, second by second, and time_to_coverage.json's levels equal the levels
///   interpolated here from the CSV curve (one trial: no ci95; unreached: the duration);
/// - bytes: each robot's link log ends at its stats.json bytes_published; what each robot received equals
///   what the other published, and what the mothership counted from each robot equals what it published
///   (the mission settled, so everything was delivered); the CSV's bytes are its link log's at each second;
/// - the robots explored (plans made, distance flown) and their lateness is reported;
/// - the closest approach of the two robots equals the one interpolated here from their flown.csv every
///   0.1 s of team time (the bench's ground-truth contact counts sample the same way).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using nlohmann::json;

constexpr const char* kWorld = "procedural:seed=3,length=60,branches=1,chambers=0";
constexpr double kTruthResolution = 0.4;

/// Rows of numbers of a CSV whose first line is @p header.
std::vector<std::vector<double>> read_csv(const std::filesystem::path& file, const std::string& header) {
  std::istringstream in(read_file(file));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, header) << file;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

/// The first time the curve (time, coverage) reaches @p level, linearly interpolated; -1: never.
double reach(const std::vector<std::pair<double, double>>& curve, double level) {
  for (std::size_t k = 0; k < curve.size(); ++k) {
    if (curve[k].second < level) continue;
    if (k == 0) return curve[0].first;
    const auto [t0, c0] = curve[k - 1];
    const auto [t1, c1] = curve[k];
    return t0 + (level - c0) / (c1 - c0) * (t1 - t0);
  }
  return -1.0;
}

/// Runs one trial of @p method at @p rate for @p duration team seconds and checks it (see the file comment).
void check_one_trial(const std::string& method, const std::string& rate, double duration,
                     const std::string& domain, const std::vector<std::string>& mode = {"--mode", "dds"}) {
  ScratchDir dir;
  std::vector<std::string> argv = {(binary_dir() / "tools" / "speleo-bench").string(),
                                   "explore",
                                   "--robots",
                                   "2",
                                   "--method",
                                   method,
                                   "--rate",
                                   rate,
                                   "--trials",
                                   "1",
                                   "--duration",
                                   std::to_string(duration),
                                   "--domain",
                                   domain,
                                   "--budget",
                                   "20",
                                   "--margin",
                                   "45",
                                   "--world",
                                   kWorld,
                                   "--truth-resolution",
                                   std::to_string(kTruthResolution),
                                   "--output",
                                   dir.path().string(),
                                   "--quiet"};
  argv.insert(argv.end(), mode.begin(), mode.end());
  const auto r = run_command(argv, 170);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // time_to_coverage.json: {"<method>": {"<rate>": {"25": {"mean", "ci95"}, ...}}}
  const json ttc = json::parse(read_file(dir / "time_to_coverage.json"));
  ASSERT_EQ(ttc.size(), 1u) << ttc.dump(2);
  ASSERT_EQ(ttc[method].size(), 1u);
  const json& levels = ttc[method][rate];
  ASSERT_EQ(levels.size(), 4u);
  const json summary = json::parse(read_file(dir / "summary.json"));
  EXPECT_EQ(summary["mode"], mode.at(1));
  const json& trial = summary["configurations"][0]["trials"][0];
  EXPECT_TRUE(trial["mission_ok"].get<bool>()) << trial.dump(2);
  EXPECT_EQ(trial["stop_reason"], "settled") << trial.dump(2);
  const std::filesystem::path run = dir / trial["run"].get<std::string>() / "run";
  const double t0 = trial["team_time_zero_s"].get<double>();

  // The ground truth, built here.
  const sim::World world = sim::load_world(kWorld);
  const sim::RayScene scene(world.mesh);
  sim::GroundTruthOptions gt;
  gt.resolution_m = kTruthResolution;
  const sim::VoxelGrid truth = sim::ground_truth_voxels(world, scene, gt);
  std::size_t targets = 0;
  for (sim::VoxelState s : truth.cells) targets += s != sim::VoxelState::outside ? 1 : 0;
  ASSERT_GT(targets, 1000u);

  // Each robot's log: the lattice it recorded on, its voxels by the team time their frame was recorded.
  std::vector<std::pair<double, std::size_t>> events;
  std::map<int, json> stats;
  std::map<int, std::vector<std::vector<double>>> link;
  for (int id : {1, 2}) {
    const std::filesystem::path rd = run / "robots" / std::to_string(id);
    stats[id] = json::parse(read_file(rd / "stats.json"));
    const json& lattice = stats[id]["coverage_log"]["lattice"];
    EXPECT_NEAR(lattice["resolution"].get<double>(), truth.resolution_m, 1e-12);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(lattice["origin"][a].get<double>(), truth.origin[a], 1e-9);
      EXPECT_EQ(lattice["size"][a].get<int>(), truth.size[a]);
    }
    const auto frames = read_csv(rd / "coverage_frames.csv", "frame,due_team_s,done_team_s,rays,new_voxels");
    ASSERT_GT(frames.size(), 10u) << id;
    std::map<long long, double> done;
    double fresh = 0.0;
    for (const auto& f : frames) {
      done[std::llround(f[0])] = std::max(f[1], f[2]) - t0;  // recorded, but not before the time it shows
      fresh += f[4];
    }
    const auto voxels = read_csv(rd / "observed_voxels.csv", "frame,index");
    EXPECT_EQ(static_cast<double>(voxels.size()), fresh) << id;
    for (const auto& v : voxels) {
      ASSERT_TRUE(done.count(std::llround(v[0]))) << id;
      ASSERT_LT(v[1], static_cast<double>(truth.cells.size()));
      events.emplace_back(done[std::llround(v[0])], static_cast<std::size_t>(v[1]));
    }
    link[id] = read_csv(rd / "link_log.csv", "team_s,bytes_sent,bytes_received");
    ASSERT_FALSE(link[id].empty());
    // Its link log ends at its own counts.
    EXPECT_EQ(link[id].back()[1], stats[id]["bytes_published"].get<double>()) << id;
    EXPECT_EQ(link[id].back()[2], stats[id]["peer_bytes_received"].get<double>()) << id;
    EXPECT_GT(stats[id]["explore"]["plans"].get<int>(), 3) << id;
    EXPECT_GT(stats[id]["explore"]["distance_flown_m"].get<double>(), 1.0) << id;
  }

  // The curve recomputed here against the trial CSV, second by second.
  const auto csv =
      read_csv(dir / trial["csv"].get<std::string>(),
               "time_s,coverage,robot0_sent_bytes,robot0_received_bytes,robot0_x,robot0_y,robot0_z,"
               "robot1_sent_bytes,robot1_received_bytes,robot1_x,robot1_y,robot1_z");
  ASSERT_EQ(csv.size(), static_cast<std::size_t>(duration) + 1);
  std::sort(events.begin(), events.end());
  std::vector<bool> seen(truth.cells.size(), false);
  std::size_t observed = 0, next = 0;
  std::vector<std::pair<double, double>> curve;
  for (const auto& row : csv) {
    const double t = row[0];
    for (; next < events.size() && events[next].first <= t + 1e-9; ++next) {
      if (seen[events[next].second]) continue;
      seen[events[next].second] = true;
      observed += truth.cells[events[next].second] != sim::VoxelState::outside ? 1 : 0;
    }
    const double coverage = static_cast<double>(observed) / static_cast<double>(targets);
    EXPECT_NEAR(row[1], coverage, 1e-6) << "t = " << t;
    curve.emplace_back(t, row[1]);
    // Bytes at t: each robot's link log then (robot i of the CSV is robot id i + 1).
    for (int id : {1, 2}) {
      double sent = 0.0, received = 0.0;
      for (const auto& l : link[id]) {
        if (l[0] > t + t0 + 1e-9) break;
        sent = l[1];
        received = l[2];
      }
      const std::size_t base = 2 + 5 * static_cast<std::size_t>(id - 1);
      EXPECT_EQ(row[base], sent) << "t = " << t << " robot " << id;
      EXPECT_EQ(row[base + 1], received) << "t = " << t << " robot " << id;
    }
  }
  EXPECT_GT(curve.back().second, 0.05) << "the team saw little of the cave";
  EXPECT_NEAR(trial["final_coverage"].get<double>(), curve.back().second, 1e-6);

  // The levels, interpolated here from the CSV curve.
  const double level_values[] = {0.25, 0.50, 0.75, 0.85};
  const char* level_keys[] = {"25", "50", "75", "85"};
  for (int l = 0; l < 4; ++l) {
    const double t = reach(curve, level_values[l]);
    EXPECT_TRUE(levels[level_keys[l]]["ci95"].is_null()) << level_keys[l];  // one trial
    EXPECT_NEAR(levels[level_keys[l]]["mean"].get<double>(), t < 0.0 ? duration : t, 1e-3) << level_keys[l];
    if (t < 0.0) {
      EXPECT_TRUE(trial["time_to_coverage_s"][level_keys[l]].is_null());
    } else {
      EXPECT_NEAR(trial["time_to_coverage_s"][level_keys[l]].get<double>(), t, 1e-3);
    }
  }

  // Bytes against the other side's counts: the peer's, and the mothership's.
  const double sent1 = stats[1]["bytes_published"].get<double>(),
               sent2 = stats[2]["bytes_published"].get<double>();
  EXPECT_GT(sent1, 0.0);
  EXPECT_GT(sent2, 0.0);
  EXPECT_EQ(stats[1]["peer_bytes_received"].get<double>(), sent2);
  EXPECT_EQ(stats[2]["peer_bytes_received"].get<double>(), sent1);
  const json& ms = trial["mothership_bytes_received"];
  ASSERT_TRUE(ms.is_object()) << trial.dump(2);
  EXPECT_EQ(ms["1"].get<double>(), sent1);
  EXPECT_EQ(ms["2"].get<double>(), sent2);
  const json mothership = json::parse(read_file(run / "mothership" / "summary.json"));
  for (const json& m : method == "gmm" ? mothership["robots"] : mothership["baseline"]["robots"])
    EXPECT_EQ(m["bytes_received"].get<double>(),
              stats[m["robot_id"].get<int>()]["bytes_published"].get<double>());

  // Closest approach, from the robots' own flown.csv (team_s, x, y, z) interpolated here every 0.1 s.
  std::map<int, std::vector<std::vector<double>>> flown;
  for (int id : {1, 2})
    flown[id] = read_csv(run / "robots" / std::to_string(id) / "flown.csv", "unix_s,team_s,x,y,z,yaw");
  const auto at = [&](int id, double t) {
    const auto& rows = flown[id];
    if (t <= rows.front()[1]) return std::array<double, 3>{rows.front()[2], rows.front()[3], rows.front()[4]};
    for (std::size_t k = 1; k < rows.size(); ++k) {
      if (rows[k][1] <= t) continue;
      const double w = (t - rows[k - 1][1]) / (rows[k][1] - rows[k - 1][1]);
      std::array<double, 3> p{};
      for (int a = 0; a < 3; ++a) p[a] = rows[k - 1][2 + a] + w * (rows[k][2 + a] - rows[k - 1][2 + a]);
      return p;
    }
    return std::array<double, 3>{rows.back()[2], rows.back()[3], rows.back()[4]};
  };
  double closest = 1e300;
  for (int k = 0; 0.1 * k <= duration + 1e-9; ++k) {
    const auto a = at(1, t0 + 0.1 * k), b = at(2, t0 + 0.1 * k);
    closest = std::min(closest, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
  }
  EXPECT_NEAR(trial["min_robot_distance_m"].get<double>(), closest, 1e-6);
  for (const json& robot : trial["robots"]) {
    EXPECT_GT(robot["min_wall_clearance_m"].get<double>(), 0.0) << robot.dump(2);
    EXPECT_LE(robot["min_wall_clearance_m"].get<double>(), 2.0) << robot.dump(2);
  }

  // Lateness is reported per robot.
  for (const json& robot : trial["robots"]) {
    EXPECT_GT(robot["frames_processed"].get<int>(), 10) << robot.dump(2);
    EXPECT_LE(robot["frames_processed"].get<int>(), robot["frames_due"].get<int>()) << robot.dump(2);
    EXPECT_LE(robot["frame_lateness_s"]["p50"].get<double>(), robot["frame_lateness_s"]["max"].get<double>());
    EXPECT_TRUE(robot["plan_lateness_s"].is_object()) << robot.dump(2);
  }
  for (const std::string& plot : {"coverage_" + method + "_" + rate + ".png",
                                  "data_" + method + "_" + rate + ".png", std::string("coverage_mean.png")})
    EXPECT_TRUE(std::filesystem::exists(dir / "plots" / plot)) << plot;
}

TEST(ExploreDds, OneGmmTrialOfRealRobotsAtAQuarterMegabitIsScoredFromTheirOwnRays) {
  check_one_trial("gmm", "0.25", 25.0, "181");
}

// og over DDS: the robots plan on grids built from their own rays and their peer's change sets. Unlimited,
// so that the trial settles soon after its duration (at 0.25 Mbit/s the change sets queue for a minute).
TEST(ExploreDds, OneOgTrialOfRealRobotsWithoutALinkLimitIsScoredFromTheirOwnRays) {
  check_one_trial("og", "unlimited", 20.0, "182");
}

// --mode tc: each process in its own network namespace (prefix spl171), each robot's link a 250 kbit/s tc tbf
// (its map traffic under a flow controller at 0.8 of that). Needs root / CAP_NET_ADMIN, else skipped.
TEST(ExploreDds, OneGmmTrialBehindTcTokenBucketFiltersIsScoredFromTheirOwnRays) {
  const auto check =
      run_command({(source_dir() / "deploy" / "netns" / "speleo-netns.sh").string(), "check"}, 30);
  if (check.exit_code != 0) GTEST_SKIP() << "no network namespaces here: " << check.output;
  check_one_trial("gmm", "0.25", 25.0, "183",
                  {"--mode", "tc", "--netns-prefix", "spl171", "--netns-subnet", "10.77.171"});
}

}  // namespace
}  // namespace speleo::test

namespace speleo::test {
namespace {

// A trial whose robots leave nothing to score (here: a "robot" that exits at once) is left out of the
// statistics, named in summary.json with its problem, and the sweep goes on and exits 1.
TEST(ExploreDds, TrialsWhoseRobotsLeftNoLogsAreLeftOutAndTheSweepSaysSo) {
  ScratchDir dir;
  const auto r = run_command({(binary_dir() / "tools" / "speleo-bench").string(),
                              "explore",
                              "--mode",
                              "dds",
                              "--robots",
                              "2",
                              "--method",
                              "gmm",
                              "--rate",
                              "0.25",
                              "--trials",
                              "2",
                              "--duration",
                              "5",
                              "--domain",
                              "184",
                              "--margin",
                              "10",
                              "--world",
                              kWorld,
                              "--truth-resolution",
                              std::to_string(kTruthResolution),
                              "--robot-bin",
                              "/bin/true",
                              "--output",
                              dir.path().string(),
                              "--quiet"},
                             120);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("2 trial(s) could not be scored"), std::string::npos) << r.output;
  const json ttc = json::parse(read_file(dir / "time_to_coverage.json"));
  EXPECT_TRUE(ttc["gmm"]["0.25"].is_null()) << ttc.dump(2);
  const json summary = json::parse(read_file(dir / "summary.json"));
  const json& trials = summary["configurations"][0]["trials"];
  ASSERT_EQ(trials.size(), 2u);
  for (const json& t : trials) {
    EXPECT_FALSE(t["scored"].get<bool>());
    EXPECT_FALSE(t["mission_ok"].get<bool>());
    EXPECT_NE(t["problem"].get<std::string>().find("stats.json"), std::string::npos) << t.dump(2);
  }
}

}  // namespace
}  // namespace speleo::test
