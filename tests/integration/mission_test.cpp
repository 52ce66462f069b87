/// @file mission_test.cpp
/// @brief speleo-mission with real robot processes: two robots in the procedural cave over UDP loopback and
/// over shared memory (the second with a late-joining robot), and in the LTU cave world when its data is
/// present, each robot's final grid checked against the
/// simulator's ground truth; malformed mission files rejected with the field named.
///
/// Ground-truth check. A robot's *peer-only* voxels are those occupied in its grid.bin (own and peers'
/// keyframes) and never observed in its grid_own.bin (own keyframes only): what it knows only from the
/// other robot. Each is moved into the mission frame with the robot's start transform and must lie within
/// one truth voxel (the 3x3x3 neighbourhood at the grid's 0.2 m resolution, so within 0.2-0.35 m) of a
/// ground-truth occupied voxel (speleo::sim::occupied_voxels: triangles overlapping the voxel). GMM
/// sampling scatters a few hits off the wall by about a component's sigma, so the threshold is 85 % (measured
/// 97.7-99.4 % in the procedural cave over UDP and SHM, 91.7-95.8 % in the LTU cave; the robots' own voxels
/// 98.4-99.9 %). A control maps the same voxels with the
/// identity instead of the start transform (the error of forgetting eq. 1): then at most half as many may
/// land on walls (measured 0.2-19 %).

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "speleo/robot_agent/grid_file.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

[[nodiscard]] std::filesystem::path mission_bin() {
  return binary_dir() / "deploy" / "mission" / "speleo-mission";
}
[[nodiscard]] std::filesystem::path cave_mission() {
  return source_dir() / "deploy" / "missions" / "two-robot-cave.yaml";
}

/// Share of @p centres (robot map frame) within one voxel of a truth-occupied voxel, after @p to_world.
[[nodiscard]] double share_on_walls(const std::vector<Eigen::Vector3d>& centres,
                                    const geometry::Pose& to_world, const sim::VoxelGrid& truth) {
  if (centres.empty()) return 0.0;
  std::size_t near = 0;
  for (const Eigen::Vector3d& c : centres) {
    const auto v = truth.voxel_of(to_world.apply(c));
    if (!v) continue;
    bool hit = false;
    for (int dz = -1; dz <= 1 && !hit; ++dz)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dx = -1; dx <= 1 && !hit; ++dx) {
          const int i = v->x() + dx, j = v->y() + dy, k = v->z() + dz;
          hit = truth.in_grid(i, j, k) && truth.at(i, j, k) == sim::VoxelState::occupied;
        }
    near += hit ? 1 : 0;
  }
  return static_cast<double>(near) / static_cast<double>(centres.size());
}

/// Occupied in @p all, unknown (not stored) in @p own.
[[nodiscard]] std::vector<Eigen::Vector3d> peer_only(const robot_agent::GridFile& all,
                                                     const robot_agent::GridFile& own) {
  EXPECT_EQ(all.dims, own.dims);
  EXPECT_EQ(all.origin, own.origin);
  std::vector<Eigen::Vector3d> out;
  std::size_t j = 0;
  for (const occupancy::CellChange& c : all.cells) {
    while (j < own.cells.size() && own.cells[j].index < c.index) ++j;
    const bool seen_by_own = j < own.cells.size() && own.cells[j].index == c.index;
    if (!seen_by_own && c.log_odds >= all.occupied_log_odds) out.push_back(all.centre(c.index));
  }
  return out;
}

struct MissionCase {
  std::string name;
  std::string mission;  ///< under deploy/missions/
  std::string data;     ///< outside data the mission needs (under data_dir()); empty: none
  std::string transport;
  std::uint32_t domain_id = 0;
  double late_start_s = 0.0;  ///< robot 2 starts this much later (a late joiner catching up)
};

void PrintTo(const MissionCase& c, std::ostream* out) {
  *out << c.mission << " over " << c.transport << " in domain " << c.domain_id << ", robot 2 "
       << c.late_start_s << " s late";
}

class TwoRobotMission : public ::testing::TestWithParam<MissionCase> {};

TEST_P(TwoRobotMission, EachRobotsGridHoldsThePeersObservationsWhereTheCaveWallsAre) {
  const MissionCase& mc = GetParam();
  if (!mc.data.empty() && !data_file(mc.data)) GTEST_SKIP() << data_skip_message(mc.data);
  ScratchDir dir;
  const std::filesystem::path source = source_dir() / "deploy" / "missions" / mc.mission;
  std::string mission = read_file(source);
  // Relative world paths are resolved from the mission file's folder: keep the copy beside it.
  const std::string world_line = "world: ../../../shared/data/";
  if (const std::size_t w = mission.find(world_line); w != std::string::npos)
    mission.replace(w, world_line.size(), "world: " + data_dir().string() + "/");
  if (mc.late_start_s > 0.0) {
    const std::string at = "  - id: 2\n";
    const std::size_t pos = mission.find(at);
    ASSERT_NE(pos, std::string::npos);
    mission.insert(pos + at.size(), "    start_delay_s: " + std::to_string(mc.late_start_s) + "\n");
  }
  const std::filesystem::path file = dir / "mission.yaml";
  write_file(file, mission);
  const std::filesystem::path out = dir / "out";
  const CommandResult r = run_command(
      {mission_bin().string(), "run", file.string(), "--output", out.string(), "--domain",
       std::to_string(mc.domain_id), "--transport", mc.transport, "--record-own-only", "--duration", "45"},
      90);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_file(out / "mission.json"));
  EXPECT_EQ(report["stop_reason"], "settled") << r.output;
  EXPECT_TRUE(report["all_settled"].get<bool>());

  const robot_agent::RobotOptions robot1 =
      robot_agent::load_robot_options(out / "robots" / "1" / "robot.yaml");
  sim::WorldLoadOptions wo;
  wo.skip_missing = robot1.input.flight.skip_missing;
  const sim::World world = sim::load_world(robot1.input.flight.world, wo);
  const sim::VoxelGrid truth = sim::occupied_voxels(world.mesh, robot1.grid.resolution);
  std::map<std::uint32_t, nlohmann::json> stats;
  for (std::uint32_t id : {1u, 2u}) {
    stats[id] = nlohmann::json::parse(read_file(out / "robots" / std::to_string(id) / "stats.json"));
  }
  for (std::uint32_t id : {1u, 2u}) {
    SCOPED_TRACE("robot " + std::to_string(id));
    const std::uint32_t peer = 3 - id;
    const nlohmann::json& s = stats[id];
    EXPECT_GT(s["keyframes_published"].get<int>(), 3);
    EXPECT_EQ(s["bytes_published"].get<std::uint64_t>() > 0, true);
    // Every keyframe the peer published was received and applied here, with no gap (late joiner included).
    EXPECT_EQ(s["peer_keyframes_received"], stats[peer]["keyframes_published"]);
    EXPECT_EQ(s["peer_keyframes_applied"], stats[peer]["keyframes_published"]);
    EXPECT_EQ(s["sequence_gaps"], 0);
    EXPECT_EQ(s["peer_keyframes_rejected"], 0);

    const std::filesystem::path rd = out / "robots" / std::to_string(id);
    const robot_agent::RobotOptions options = robot_agent::load_robot_options(rd / "robot.yaml");
    const robot_agent::GridFile all = robot_agent::read_grid_file(rd / "grid.bin");
    const robot_agent::GridFile own = robot_agent::read_grid_file(rd / "grid_own.bin");
    const std::vector<Eigen::Vector3d> peer_cells = peer_only(all, own);
    const double share = share_on_walls(peer_cells, options.start_transform, truth);
    const double control = share_on_walls(peer_cells, geometry::Pose(), truth);
    const double own_share = share_on_walls(own.occupied_centres(), options.start_transform, truth);
    std::cout << "robot " << id << ": " << peer_cells.size() << " peer-only occupied voxels, "
              << 100.0 * share << " % within one voxel of a wall (own voxels: " << 100.0 * own_share
              << " %; without the start transform: " << 100.0 * control << " %)" << std::endl;
    EXPECT_GE(peer_cells.size(), 300u);
    EXPECT_GE(share, 0.85);
    EXPECT_LT(control, 0.5 * share);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Transports, TwoRobotMission,
    ::testing::Values(MissionCase{"procedural_udp", "two-robot-cave.yaml", "", "udp", 60, 0.0},
                      MissionCase{"procedural_shm_late_joiner", "two-robot-cave.yaml", "", "shm", 61, 4.0},
                      MissionCase{"ltu_cave_udp", "two-robot-ltu-cave.yaml",
                                  "caves/ltu_cave_world/cave_world1.world", "udp", 62, 0.0}),
    [](const ::testing::TestParamInfo<MissionCase>& i) { return i.param.name; });

/// A mission with one bad field; speleo-mission must refuse it naming the field, start nothing.
void expect_rejected(const std::string& from, const std::string& to, const std::string& field) {
  ScratchDir dir;
  std::string mission = read_file(cave_mission());
  const std::size_t pos = mission.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  mission.replace(pos, from.size(), to);
  write_file(dir / "bad.yaml", mission);
  const CommandResult r = run_command(
      {mission_bin().string(), "run", (dir / "bad.yaml").string(), "--output", (dir / "out").string()}, 30);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(field), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "robots")) << "robots were started";
}

TEST(MissionFile, StartTransformWithFiveNumbersIsRejectedNamingTheRobotsField) {
  expect_rejected("[33.69, 13.78, -0.74, 0.0, 0.0, -3.0]", "[33.69, 13.78, -0.74, 0.0, 0.0]",
                  "robots[1].start_transform");
}

TEST(MissionFile, UnknownTransportIsRejectedNamingTheField) {
  expect_rejected("transport: udp", "transport: tcp", "dds.transport");
}

TEST(MissionFile, NegativeLambdaIsRejectedNamingTheField) {
  expect_rejected("lambda: 0.6", "lambda: -0.2", "keyframes.lambda");
}

TEST(MissionFile, DuplicateRobotIdIsRejectedNamingTheField) {
  expect_rejected("  - id: 2\n", "  - id: 1\n", "robots[1].id");
}

TEST(MissionFile, MisspeltFieldIsRejectedRatherThanIgnored) {
  expect_rejected("resolution: 0.2", "resolutoin: 0.2", "grid.resolutoin");
}

}  // namespace
}  // namespace speleo::test
