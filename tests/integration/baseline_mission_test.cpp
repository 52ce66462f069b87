/// @file baseline_mission_test.cpp
/// @brief `method: og` and `method: om` missions with real processes (issue 7 item 3): speleo-mission
/// starts two speleo-robot processes and the mothership; the robots raytrace their raw depth points into
/// their own baseline maps and exchange change sets on speleo/og_changes or speleo/octomap_changes.
///
/// Oracles. (1) A second process: each robot writes the occupied voxels of every source it holds
/// (baseline_occupied_keys.csv, rows `map,x,y,z`); the peer's voxels as received here must be exactly the
/// peer's own occupied voxels as the peer itself holds them, and so must the mothership's copy of each
/// robot. (2) The simulator's ground truth: each robot's own occupied voxels (mission frame, the lattice
/// anchored at 0) must lie within one voxel of a truth-occupied voxel (>= 85 %; a wrong frame puts most
/// of them in the rock or the air). (3) The mothership's exported map.bt, read back with liboctomap, holds
/// occupied leaves from both robots' own maps.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using Key = std::array<int, 3>;
using KeySets = std::map<std::string, std::set<Key>>;

[[nodiscard]] std::filesystem::path mission_bin() {
  return binary_dir() / "deploy" / "mission" / "speleo-mission";
}

constexpr double kResolution = 0.2;

/// A short two-robot flight in the procedural cave (the first legs of two-robot-cave.yaml: robot 1 from the
/// mouth, robot 2 from 38 m in), small frames, no link budget (the test checks content, not timing).
[[nodiscard]] std::string mission_yaml(const std::string& method, std::uint32_t domain) {
  return "mission: baseline-" + method + "\n" +
         "duration_s: 60\nstop_when_settled: true\nstop_timeout_s: 10\nworld: procedural:seed=7\n"
         "dds: {domain_id: " +
         std::to_string(domain) +
         ", transport: udp}\n"
         "method: " +
         method +
         "\n"
         "baseline: {resolution: 0.2}\n"
         "grid: {size_m: [20, 20, 8], resolution: 0.4, max_range: 8.0}\n"
         "camera: {width: 80, height: 60, min_range: 0.1, max_range: 8.0, noise: true}\n"
         "mothership: {export_period_s: 1}\n"
         "robots:\n"
         "  - id: 1\n"
         "    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]\n"
         "    input:\n"
         "      kind: flight\n"
         "      rate_hz: 5\n"
         "      waypoints: [[0.00, 0.00, 0.00, 0.23], [3.88, 0.91, -0.13], [7.82, 1.59, 0.05]]\n"
         "  - id: 2\n"
         "    start_transform: [33.69, 13.78, -0.74, 0.0, 0.0, -3.0]\n"
         "    input:\n"
         "      kind: flight\n"
         "      rate_hz: 5\n"
         "      waypoints: [[33.69, 13.78, -0.74, -3.0], [29.77, 13.22, -0.97], [26.37, 11.18, -0.80]]\n";
}

[[nodiscard]] KeySets read_keys(const std::filesystem::path& csv) {
  KeySets out;
  std::istringstream in(read_file(csv));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "map,x,y,z") << csv;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string map, x, y, z;
    std::getline(row, map, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    std::getline(row, z, ',');
    out[map].insert({std::stoi(x), std::stoi(y), std::stoi(z)});
  }
  return out;
}

/// Share of @p keys (lattice anchored at 0, mission frame) within one voxel of a truth-occupied voxel.
[[nodiscard]] double share_on_walls(const std::set<Key>& keys, const sim::VoxelGrid& truth) {
  std::size_t near = 0;
  for (const Key& k : keys) {
    const Eigen::Vector3d c((k[0] + 0.5) * kResolution, (k[1] + 0.5) * kResolution,
                            (k[2] + 0.5) * kResolution);
    const auto v = truth.voxel_of(c);
    bool hit = false;
    for (int dz = -1; v && dz <= 1 && !hit; ++dz)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dx = -1; dx <= 1 && !hit; ++dx) {
          const int i = v->x() + dx, j = v->y() + dy, l = v->z() + dz;
          hit = truth.in_grid(i, j, l) && truth.at(i, j, l) == sim::VoxelState::occupied;
        }
    near += hit ? 1 : 0;
  }
  return keys.empty() ? 0.0 : static_cast<double>(near) / static_cast<double>(keys.size());
}

/// Occupied leaves of a .bt file, as finest-level lattice keys.
[[nodiscard]] std::set<Key> bt_occupied(const std::filesystem::path& bt) {
  octomap::OcTree tree(kResolution);
  std::ifstream in(bt, std::ios::binary);
  EXPECT_TRUE(tree.readBinary(in)) << bt;
  std::set<Key> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    // writeBinary prunes: a coarser leaf stands for every finest voxel it covers.
    const int n = static_cast<int>(std::lround(it.getSize() / kResolution));
    const octomap::point3d c = it.getCoordinate();
    Key lo{};
    for (int a = 0; a < 3; ++a)
      lo[a] = static_cast<int>(std::lround((c(a) - 0.5 * it.getSize()) / kResolution));
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) out.insert({lo[0] + x, lo[1] + y, lo[2] + z});
  }
  return out;
}

struct BaselineCase {
  std::string method;
  std::uint32_t domain_id = 0;
};

void PrintTo(const BaselineCase& c, std::ostream* out) {
  *out << "method " << c.method << " in domain " << c.domain_id;
}

class BaselineMission : public ::testing::TestWithParam<BaselineCase> {};

TEST_P(BaselineMission, RobotsAndMothershipHoldEachRobotsChangeSetsExactly) {
  const BaselineCase& bc = GetParam();
  ScratchDir dir;
  write_file(dir / "mission.yaml", mission_yaml(bc.method, bc.domain_id));
  const std::filesystem::path out = dir / "out";
  const CommandResult r = run_command(
      {mission_bin().string(), "run", (dir / "mission.yaml").string(), "--output", out.string()}, 100);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(read_file(out / "mission.json"));
  EXPECT_EQ(report["stop_reason"], "settled") << r.output;

  sim::WorldLoadOptions wo;
  const sim::World world = sim::load_world("procedural:seed=7", wo);
  const sim::VoxelGrid truth = sim::occupied_voxels(world.mesh, kResolution);
  std::map<std::uint32_t, nlohmann::json> stats;
  std::map<std::uint32_t, KeySets> keys;
  for (std::uint32_t id : {1u, 2u}) {
    const std::filesystem::path rd = out / "robots" / std::to_string(id);
    stats[id] = nlohmann::json::parse(read_file(rd / "stats.json"));
    keys[id] = read_keys(rd / "baseline_occupied_keys.csv");
  }
  for (std::uint32_t id : {1u, 2u}) {
    SCOPED_TRACE("robot " + std::to_string(id));
    const std::uint32_t peer = 3 - id;
    const nlohmann::json& s = stats[id];
    EXPECT_EQ(s["method"], bc.method);
    EXPECT_GT(s["change_sets_published"].get<int>(), 5);
    EXPECT_GT(s["bytes_published"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(s["keyframes_published"], 0);  // no GMMs in a baseline mission
    EXPECT_EQ(s["peer_change_sets_received"], stats[peer]["change_sets_published"]);
    EXPECT_EQ(s["peer_change_sets_applied"], stats[peer]["change_sets_published"]);
    EXPECT_EQ(s["baseline"]["peer_chunks_rejected"], 0);
    EXPECT_EQ(s["baseline"]["peer_bytes_received"], stats[peer]["bytes_published"]);
    const std::string me = std::to_string(id), other = std::to_string(peer);
    // The peer's map as received here is the peer's own map, voxel for voxel.
    EXPECT_GE(keys[peer][other].size(), 200u);
    EXPECT_EQ(keys[id][other], keys[peer][other]);
    // The fused local map holds voxels only the peer observed.
    std::size_t peer_only = 0;
    for (const Key& k : keys[id]["fused"]) peer_only += keys[id][me].count(k) == 0 ? 1 : 0;
    EXPECT_GE(peer_only, 100u);
    const double share = share_on_walls(keys[id][me], truth);
    std::cout << bc.method << " robot " << id << ": " << keys[id][me].size() << " own occupied voxels, "
              << 100.0 * share << " % within one voxel of a wall; " << peer_only
              << " occupied voxels only from the peer; " << s["bytes_published"] << " bytes in "
              << s["change_sets_published"] << " change sets" << std::endl;
    EXPECT_GE(share, 0.85);
  }

  const std::filesystem::path md = out / "mothership";
  const KeySets mk = read_keys(md / "baseline_occupied_keys.csv");
  const nlohmann::json summary = nlohmann::json::parse(read_file(md / "summary.json"));
  EXPECT_EQ(summary["baseline"]["method"], bc.method);
  EXPECT_EQ(summary["baseline"]["chunks_rejected"], 0);
  const std::set<Key> bt = bt_occupied(md / "map.bt");
  for (std::uint32_t id : {1u, 2u}) {
    SCOPED_TRACE("mothership, robot " + std::to_string(id));
    const std::string me = std::to_string(id);
    EXPECT_EQ(mk.at(me), keys[id][me]);
    std::size_t in_bt = 0;
    for (const Key& k : keys[id][me]) in_bt += bt.count(k);
    EXPECT_GE(in_bt, keys[id][me].size() / 2) << "map.bt lacks robot " << id << "'s occupied voxels";
    bool found = false;
    for (const nlohmann::json& rs : summary["baseline"]["robots"]) {
      if (rs["robot_id"] != id) continue;
      found = true;
      EXPECT_EQ(rs["change_sets_received"], stats[id]["change_sets_published"]);
      EXPECT_EQ(rs["bytes_received"], stats[id]["bytes_published"]);
    }
    EXPECT_TRUE(found);
  }
  EXPECT_EQ(mk.at("fused").size(), bt.size()) << "map.bt's occupied finest leaves vs the fused map";

  // (4) The offline flight of the same mission file (speleo-bench evaluate, one process, no DDS) makes
  // the same change sets: per robot the same count and bytes (net of the chunk headers), and each robot's
  // map as the mothership received it equals that robot's offline final map, voxel for voxel.
  const std::filesystem::path eval = dir / "eval";
  const CommandResult e = run_command({(binary_dir() / "tools" / "speleo-bench").string(), "evaluate",
                                       "--mission", (dir / "mission.yaml").string(), "--run", out.string(),
                                       "--resolutions", "0.2", "--output", eval.string(), "--quiet"},
                                      120);
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const nlohmann::json ee = nlohmann::json::parse(read_file(eval / "end_to_end.json"));
  EXPECT_EQ(ee["method"], bc.method);
  EXPECT_TRUE(ee["all_equal"].get<bool>()) << ee.dump(2);
  for (std::uint32_t id : {1u, 2u}) {
    const nlohmann::json& row = ee["robots"][std::to_string(id)];
    EXPECT_EQ(row["messages"]["run"], stats[id]["change_sets_published"]);
    EXPECT_EQ(row["messages"]["offline"], stats[id]["change_sets_published"]);
    EXPECT_EQ(row["received_map"]["occupied_offline"].get<std::size_t>(), mk.at(std::to_string(id)).size());
  }
  EXPECT_EQ(ee["fused"]["predicted"].get<std::size_t>(), mk.at("fused").size());
  EXPECT_EQ(ee["mothership_bytes_received"], stats[1]["bytes_published"].get<std::uint64_t>() +
                                                 stats[2]["bytes_published"].get<std::uint64_t>());
}

INSTANTIATE_TEST_SUITE_P(Methods, BaselineMission,
                         ::testing::Values(BaselineCase{"og", 110}, BaselineCase{"om", 111}),
                         [](const ::testing::TestParamInfo<BaselineCase>& i) { return i.param.method; });

/// `method: og` with the relay chain behind the mothership (issue 7 item 3: the same robots, mothership and
/// relay): the Earth station decodes the change-set products and rebuilds each robot's map. The hops are
/// fast enough (2 Mbit/s, 1 s of light time, 10x mission clock) for everything to reach Earth within the
/// mission's 30 s, which the test checks first (nothing in transit). Oracle: the offline flight of the same
/// file (speleo-bench evaluate --run): each robot's map at Earth equals that robot's offline final map, and
/// Earth's fused map equals the mothership's.
TEST(BaselineRelayMission, EarthRebuildsEachRobotsMapFromTheChangeSetProducts) {
  ScratchDir dir;
  std::string yaml = mission_yaml("og", 117);
  yaml.replace(yaml.find("stop_when_settled: true"), 23, "stop_when_settled: false");
  yaml.replace(yaml.find("duration_s: 60"), 14, "duration_s: 30");
  yaml +=
      "relay:\n  time_scale: 10\n  hops:\n"
      "    - {name: cave_surface, rate_bps: 2000000, framing: rtps_udp_ipv4}\n"
      "    - {name: surface_orbiter, rate_bps: 2000000, framing: ccsds_prox1}\n"
      "    - {name: orbiter_earth, rate_bps: 2000000, delay_s: 1, framing: ccsds_tm_rs}\n";
  write_file(dir / "mission.yaml", yaml);
  const std::filesystem::path out = dir / "out";
  const CommandResult r = run_command(
      {mission_bin().string(), "run", (dir / "mission.yaml").string(), "--output", out.string()}, 100);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json earth = nlohmann::json::parse(read_file(out / "earth" / "summary.json"));
  ASSERT_EQ(earth["bytes_in_transit"], 0) << earth.dump(2);
  EXPECT_TRUE(earth["decode_errors"].empty()) << earth.dump(2);
  EXPECT_EQ(earth["baseline_products_decoded"], earth["products_complete"]);
  EXPECT_GT(earth["baseline_products_decoded"].get<int>(), 10);

  const CommandResult e =
      run_command({(binary_dir() / "tools" / "speleo-bench").string(), "evaluate", "--mission",
                   (dir / "mission.yaml").string(), "--run", out.string(), "--resolutions", "0.2", "--output",
                   (dir / "eval").string(), "--quiet"},
                  120);
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const nlohmann::json ee = nlohmann::json::parse(read_file(dir / "eval" / "end_to_end.json"));
  EXPECT_TRUE(ee["all_equal"].get<bool>()) << ee.dump(2);
  EXPECT_TRUE(ee["earth"]["fused_equals_mothership"].get<bool>()) << ee.dump(2);
  for (const char* id : {"1", "2"}) {
    const nlohmann::json& m = ee["robots"][id]["earth_map"];
    EXPECT_TRUE(m["equal"].get<bool>()) << "robot " << id << ": " << m.dump();
    EXPECT_GT(m["occupied_run"].get<int>(), 200) << "robot " << id;
  }
  EXPECT_EQ(ee["earth"]["fused"]["predicted"], earth["baseline_fused_occupied"]);
}

/// A mission naming an unknown method is refused, the field named, nothing started.
TEST(BaselineMissionFile, UnknownMethodIsRejectedNamingTheField) {
  ScratchDir dir;
  std::string yaml = mission_yaml("og", 112);
  yaml.replace(yaml.find("method: og"), 10, "method: voxels");
  write_file(dir / "bad.yaml", yaml);
  const CommandResult r = run_command(
      {mission_bin().string(), "run", (dir / "bad.yaml").string(), "--output", (dir / "out").string()}, 30);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("method"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "robots"));
}

TEST(BaselineMissionFile, NonPositiveBaselineResolutionIsRejectedNamingTheField) {
  ScratchDir dir;
  std::string yaml = mission_yaml("og", 112);
  yaml.replace(yaml.find("resolution: 0.2}"), 16, "resolution: 0.0}");
  write_file(dir / "bad.yaml", yaml);
  const CommandResult r = run_command(
      {mission_bin().string(), "run", (dir / "bad.yaml").string(), "--output", (dir / "out").string()}, 30);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("baseline.resolution"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "robots"));
}

}  // namespace
}  // namespace speleo::test
