/// @file explore_mission_test.cpp
/// @brief speleo-mission with two real exploring speleo-robot processes (input kind explore) in the
/// procedural cave over UDP loopback, checked against oracles that are not the robots' own beliefs:
/// - the cave: every pose either robot logged (flown.csv, mission frame, 10 Hz) is inside the simulator's
///   mesh and clear of it: 256 rays cast from the pose by the simulator's Embree scene all hit a wall (the
///   pose is enclosed) and none closer than kClearance;
/// - each other: the two logs, paired by their unix times (the other's position linearly interpolated),
///   are never closer than twice the inter-robot radius;
/// - the distance flown recomputed from the log, and the trajectories exchanged over DDS (each robot
///   received some of the other's, never more than the other published).
/// Also: the deploy mission file is valid, and bad planner fields are rejected naming the field.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

constexpr double kRobotRadius = 0.4;  // the mission's planner.robot_radius
constexpr double kClearance = 0.15;   // metres between a logged pose and the nearest cave wall, at least

[[nodiscard]] std::filesystem::path mission_bin() {
  return binary_dir() / "deploy" / "mission" / "speleo-mission";
}

struct FlownRow {
  double unix_s = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

[[nodiscard]] std::vector<FlownRow> read_flown(const std::filesystem::path& file) {
  std::istringstream in(read_file(file));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "unix_s,team_s,x,y,z,yaw") << file;
  std::vector<FlownRow> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
    EXPECT_EQ(v.size(), 6u) << line;
    if (v.size() != 6) continue;
    rows.push_back({v[0], Eigen::Vector3d(v[2], v[3], v[4])});
  }
  return rows;
}

[[nodiscard]] double path_length(const std::vector<FlownRow>& rows) {
  double d = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) d += (rows[i].position - rows[i - 1].position).norm();
  return d;
}

/// Unit directions spread over the sphere (Fibonacci lattice).
[[nodiscard]] std::vector<Eigen::Vector3d> sphere_directions(int n) {
  std::vector<Eigen::Vector3d> out;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1.0 - z * z);
    out.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return out;
}

/// Distance to the nearest wall hit along the directions; infinity when some ray escapes (not enclosed).
[[nodiscard]] double wall_clearance(const sim::RayScene& scene, const Eigen::Vector3d& p,
                                    const std::vector<Eigen::Vector3d>& directions) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& d : directions) {
    const auto hit = scene.intersect(p, d, 0.0, 200.0);
    if (!hit) return -1.0;  // escapes: outside the cave (or through a hole in the wall)
    nearest = std::min(nearest, hit->t);
  }
  return nearest;
}

/// Smallest distance between the two logs at equal unix times (b interpolated at a's times).
[[nodiscard]] double closest_approach(const std::vector<FlownRow>& a, const std::vector<FlownRow>& b,
                                      std::size_t& pairs) {
  double best = std::numeric_limits<double>::infinity();
  pairs = 0;
  std::size_t j = 0;
  for (const FlownRow& r : a) {
    while (j + 1 < b.size() && b[j + 1].unix_s < r.unix_s) ++j;
    if (j + 1 >= b.size() || b[j].unix_s > r.unix_s) continue;
    const double span = b[j + 1].unix_s - b[j].unix_s;
    const double w = span > 0 ? (r.unix_s - b[j].unix_s) / span : 0.0;
    const Eigen::Vector3d q = (1.0 - w) * b[j].position + w * b[j + 1].position;
    best = std::min(best, (r.position - q).norm());
    ++pairs;
  }
  return best;
}

[[nodiscard]] std::string explore_mission(std::uint32_t domain) {
  return R"(mission: explore-test
duration_s: 100
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: )" +
         std::to_string(domain) + R"(, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}
gmm: {components: 100, max_iterations: 30}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0}
mothership: {enabled: false}
planner: {budget: 100, robot_radius: 0.4, collision_radius: 0.5, lead_s: 0.4}
robots:
  - id: 1
    start_transform: [3.88, 0.91, -0.13, 0.0, 0.0, 0.2]
    input: {kind: explore, start: [3.88, 0.91, -0.13, 0.2], rate_hz: 5, duration_s: 20, time_scale: 0.5}
    planner: {seed: 11}
  - id: 2
    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]
    input: {kind: explore, start: [0.0, 0.0, 0.0, 0.23], rate_hz: 5, duration_s: 20, time_scale: 0.5}
    planner: {seed: 22}
)";
}

TEST(ExploreMission, TwoRobotsExploreAndKeepClearOfTheCaveAndOfEachOther) {
  ScratchDir dir;
  const std::filesystem::path file = dir / "mission.yaml";
  write_file(file, explore_mission(115));
  const std::filesystem::path out = dir / "out";
  const CommandResult r =
      run_command({mission_bin().string(), "run", file.string(), "--output", out.string()}, 130);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_file(out / "mission.json"));
  EXPECT_EQ(report["stop_reason"], "settled") << r.output;

  const sim::World world = sim::load_world("procedural:seed=7");
  const sim::RayScene scene(world.mesh);
  const std::vector<Eigen::Vector3d> directions = sphere_directions(256);
  std::map<std::uint32_t, nlohmann::json> explore;
  std::map<std::uint32_t, std::vector<FlownRow>> flown;
  for (std::uint32_t id : {1u, 2u}) {
    const std::filesystem::path robot = out / "robots" / std::to_string(id);
    explore[id] = nlohmann::json::parse(read_file(robot / "stats.json"))["explore"];
    flown[id] = read_flown(robot / "flown.csv");
  }
  for (std::uint32_t id : {1u, 2u}) {
    SCOPED_TRACE("robot " + std::to_string(id));
    const nlohmann::json& e = explore[id];
    const nlohmann::json& peer = explore[3 - id];
    ASSERT_TRUE(e.is_object()) << "no explore section";
    EXPECT_GE(e["plans"].get<int>(), 10);
    EXPECT_GT(e["plans_adopted"].get<int>(), 0);
    EXPECT_GE(e["trajectories_published"].get<int>(), e["plans"].get<int>());
    // Trajectories went both ways over DDS (keep-last 1: a reader may miss some, never gain any).
    const int received = e["trajectories_received_by_peer"].value(std::to_string(3 - id), 0);
    EXPECT_GE(received, 5);
    EXPECT_LE(received, peer["trajectories_published"].get<int>());
    EXPECT_EQ(e["trajectories_rejected"], 0);
    // The two plan in turn (planner stagger, the default): robot 1 at phase 0 of the 1 s team period,
    // robot 2 at 0.5; so at its cycles each holds the peer's plan made about half a period before.
    ASSERT_TRUE(e["replan_phase_s"].is_number());
    EXPECT_DOUBLE_EQ(e["replan_phase_s"].get<double>(), 0.5 * (id - 1));
    const nlohmann::json& age = e["peer_plan_age_s"];
    EXPECT_GE(age["count"].get<int>(), 5);
    EXPECT_GT(age["p50"].get<double>(), 0.2) << age;
    EXPECT_LT(age["p50"].get<double>(), 0.8) << age;
    // Flown: recomputed from the log, and as the robot counted it.
    const std::vector<FlownRow>& rows = flown[id];
    ASSERT_GT(rows.size(), 100u);
    const double length = path_length(rows);
    EXPECT_GT(length, 4.0);
    EXPECT_NEAR(e["distance_flown_m"].get<double>(), length, 0.05 * length + 0.1);
    // Never in or near the cave wall.
    double worst = std::numeric_limits<double>::infinity();
    std::size_t outside = 0;
    for (const FlownRow& row : rows) {
      const double c = wall_clearance(scene, row.position, directions);
      if (c < 0) ++outside;
      worst = std::min(worst, c < 0 ? 0.0 : c);
    }
    EXPECT_EQ(outside, 0u) << "poses outside the cave";
    EXPECT_GE(worst, kClearance) << "closest logged approach to the cave wall";
    std::cout << "robot " << id << ": flew " << length << " m, closest to the wall " << worst << " m, "
              << e["plans"] << " plans (" << e["plan_failures"] << " without a safe plan, " << e["plans_late"]
              << " late), " << e["inter_robot_rejections"] << " inter-robot rejections, plan wall ms "
              << e["plan_wall_ms"] << ", peer plan age " << e["peer_plan_age_s"] << ", trajectory latency "
              << e["trajectory_latency_s"] << "\n";
  }
  std::size_t pairs = 0;
  const double closest = closest_approach(flown[1], flown[2], pairs);
  EXPECT_GT(pairs, 100u) << "the two logs overlap in time";
  EXPECT_GE(closest, 2.0 * kRobotRadius) << "closest approach of the two robots (their logs)";
  for (std::uint32_t id : {1u, 2u}) {
    const nlohmann::json& m = explore[id]["min_peer_distance_m"];
    ASSERT_TRUE(m.is_number()) << "robot " << id << " saw no peer odometry";
    EXPECT_GE(m.get<double>(), 2.0 * kRobotRadius) << "robot " << id << " (from odometry)";
  }
  std::cout << "closest approach " << closest << " m over " << pairs << " paired samples\n";
}

TEST(ExploreMissionFile, TheDeployMissionIsValid) {
  const CommandResult r =
      run_command({mission_bin().string(), "check",
                   (source_dir() / "deploy" / "missions" / "two-robot-explore.yaml").string()},
                  30);
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

void expect_rejected(const std::string& from, const std::string& to, const std::string& field) {
  ScratchDir dir;
  std::string text = explore_mission(116);
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  write_file(dir / "bad.yaml", text);
  const CommandResult r = run_command({mission_bin().string(), "check", (dir / "bad.yaml").string()}, 30);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(field), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
}

TEST(ExploreMissionFile, ZeroBudgetIsRejectedNamingTheField) {
  expect_rejected("budget: 100", "budget: 0", "planner.budget");
}

TEST(ExploreMissionFile, MisspeltPlannerFieldOfARobotIsRejectedNamingIt) {
  expect_rejected("{seed: 22}", "{sed: 22}", "robots[1].planner.sed");
}

TEST(ExploreMissionFile, StartWithThreeNumbersIsRejectedNamingTheField) {
  expect_rejected("start: [0.0, 0.0, 0.0, 0.23]", "start: [0.0, 0.0, 0.0]", "robots[1].input.start");
}

}  // namespace
}  // namespace speleo::test
