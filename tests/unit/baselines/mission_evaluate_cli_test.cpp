// speleo-bench evaluate --mission as a subprocess, against oracles computed here: a dense OccupancyGrid
// for the OG change sets, octomap's own insertPointCloud for the OM stream, brute-force triangle tests
// for the ground truth; plus determinism and bad input.
#include <algorithm>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "speleo/baselines/fidelity.hpp"
#include "speleo/baselines/octomap_baseline.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/flight.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"
#include "test_env.hpp"

namespace {

using nlohmann::json;
using speleo::test::binary_dir;
using speleo::test::read_file;
using speleo::test::run_command;
using speleo::test::ScratchDir;

std::string bench() {
  return (binary_dir() / "tools" / "speleo-bench").string();
}

/// A closed box room, x -1..5, y -2..2, z -0.5..2.5, as an OBJ file.
void write_room(const std::filesystem::path& path) {
  std::ofstream f(path);
  const double x[2] = {-1, 5}, y[2] = {-2, 2}, z[2] = {-0.5, 2.5};
  for (int i = 0; i < 8; ++i) f << "v " << x[i & 1] << " " << y[(i >> 1) & 1] << " " << z[i >> 2] << "\n";
  // Faces of the cube on vertex indices (1-based), two triangles each.
  const int quads[6][4] = {{1, 2, 4, 3}, {5, 7, 8, 6}, {1, 5, 6, 2},
                           {3, 4, 8, 7}, {1, 3, 7, 5}, {2, 6, 8, 4}};
  for (const auto& q : quads) {
    f << "f " << q[0] << " " << q[1] << " " << q[2] << "\n";
    f << "f " << q[0] << " " << q[2] << " " << q[3] << "\n";
  }
}

/// Two robots, one pose each (a flight of one waypoint), noise off.
std::string still_mission(const std::string& robots_noise = "false") {
  return "mission: still\nduration_s: 10\nworld: room.obj\ndds: {domain_id: 85, transport: udp}\n"
         "gmm: {components: 8, max_iterations: 10}\nkeyframes: {lambda: 0.6}\n"
         "grid: {size_m: [20, 20, 10], resolution: 0.2, max_range: 5.0}\n"
         "camera: {width: 64, height: 48, min_range: 0.1, max_range: 8.0, noise: " +
         robots_noise +
         "}\nrobots:\n"
         "  - id: 1\n    start_transform: [0.5, 0, 1, 0, 0, 0]\n"
         "    input: {kind: flight, rate_hz: 10, waypoints: [[0.5, 0, 1, 0]]}\n"
         "  - id: 2\n    start_transform: [4, 1, 1.2, 0, 0, 3.0]\n"
         "    input: {kind: flight, rate_hz: 10, waypoints: [[4, 1, 1.2, 3.0]]}\n";
}

struct RobotView {
  Eigen::Vector3f origin;
  std::vector<Eigen::Vector3f> points;  ///< world frame
};

/// The robots' single frames, rendered here with the simulator (Kinect field of view at 64x48).
std::vector<RobotView> render_views(const speleo::sim::World& world) {
  const speleo::sim::RayScene scene(world.mesh);
  speleo::sensors::CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = 525.0 * 64 / 640.0;
  k.fy = 525.0 * 48 / 480.0;
  k.cx = 319.5 * 64 / 640.0;
  k.cy = 239.5 * 48 / 480.0;
  k.min_range = 0.1;
  k.max_range = 8.0;
  speleo::sim::DepthCameraOptions co;
  co.intrinsics = k;
  co.noise.enabled = false;
  const speleo::sim::DepthCamera camera(scene, co);
  const speleo::sensors::PinholeCamera pinhole(k);
  std::vector<RobotView> out;
  for (const auto& wp : {Eigen::Vector4d(0.5, 0, 1, 0), Eigen::Vector4d(4, 1, 1.2, 3.0)}) {
    speleo::sim::FlightPlan plan;
    speleo::sim::Waypoint w;
    w.position = wp.head<3>();
    w.yaw = wp[3];
    plan.waypoints.push_back(w);
    const auto poses = speleo::sim::plan_trajectory(plan, 10.0);
    EXPECT_EQ(poses.size(), 1u);
    const speleo::geometry::Pose optical = speleo::sim::DepthCamera::optical_pose(poses.front().pose);
    RobotView v;
    v.origin = optical.translation().cast<float>();
    for (const auto& p : pinhole.to_points(camera.render(poses.front().pose, 0)))
      v.points.push_back((optical.rotation().cast<float>() * p + v.origin).eval());
    out.push_back(std::move(v));
  }
  return out;
}

/// Both ways of building OM's trees (insertPointCloud at every resolution; or, with the threshold above
/// 0.1 m, rebuilt from the change sets at 0.1 m) are scored against the same oracles.
class EvaluateMissionOracles : public ::testing::TestWithParam<const char*> {};

TEST_P(EvaluateMissionOracles, BytesAndFidelityMatchIndependentOracles) {
  ScratchDir dir;
  write_room(dir / "room.obj");
  speleo::test::write_file(dir / "still.yaml", still_mission());
  const auto out = dir / "out";
  const std::string om_insert_min = GetParam();
  const auto r =
      run_command({bench(), "evaluate", "--mission", (dir / "still.yaml").string(), "--output", out.string(),
                   "--resolutions", "0.1", "0.2", "--om-insert-min-resolution", om_insert_min, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json t = json::parse(read_file(out / "mission_table.json"));
  for (const char* f : {"mission_table.md", "run.json", "transmit_time.png", "f1_vs_resolution.png"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  EXPECT_EQ(t["robots"].size(), 2u);
  EXPECT_EQ(t["flight_s"].get<double>(), 0.0);

  const speleo::sim::World world = speleo::sim::load_world((dir / "room.obj").string());
  const std::vector<RobotView> views = render_views(world);
  for (const double res : {0.1, 0.2}) {
    const std::string label = res == 0.1 ? "0.1" : "0.2";
    // OG: each robot's frame into an empty dense grid; one change set of 8 N + 24 bytes each.
    std::uint64_t og = 0, om = 0;
    speleo::baselines::VoxelSet predicted, om_predicted, seen;
    for (const RobotView& v : views) {
      speleo::occupancy::OccupancyGridOptions go;
      go.resolution = res;
      go.dims = {static_cast<std::uint32_t>(8 / res), static_cast<std::uint32_t>(6 / res),
                 static_cast<std::uint32_t>(5 / res)};
      go.centre = Eigen::Vector3d(2, 0, 1);
      speleo::occupancy::OccupancyGrid grid(go);
      grid.mark_changes();
      speleo::occupancy::InsertOptions io;
      io.max_range = 5.0;
      (void)grid.insert_points(v.origin, v.points, io);
      og += 8 * grid.changes().cells.size() + 24;
      for (std::uint32_t i = 0; i < grid.size(); ++i) {
        if (grid.occupancy(i) != speleo::occupancy::Occupancy::occupied) continue;
        const auto key = grid.key(i);
        predicted.keys.push_back(speleo::baselines::pack_key(key.x(), key.y(), key.z()));
      }
      // OM: octomap's insertPointCloud into an empty tree; its .ot is the frame's change set.
      speleo::baselines::OctoMapOptions oo;
      oo.resolution = res;
      oo.max_range = 5.0;
      speleo::baselines::OctoMapModel tree(oo);
      tree.insert_scan(v.origin, v.points);
      om += tree.serialise().size();
      const speleo::baselines::VoxelSet tree_occupied = tree.occupied_voxels();
      om_predicted.keys.insert(om_predicted.keys.end(), tree_occupied.keys.begin(), tree_occupied.keys.end());
      for (const auto& p : v.points) {
        if (!((p - v.origin).norm() <= 5.0)) continue;
        const auto key = grid.lattice().key(p);
        seen.keys.push_back(speleo::baselines::pack_key(key.x(), key.y(), key.z()));
      }
    }
    predicted.normalise();
    om_predicted.normalise();
    seen.normalise();
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(t["og"][label]["bytes"][c].get<std::uint64_t>(), og) << label;
      EXPECT_EQ(t["om"][label]["bytes"][c].get<std::uint64_t>(), om) << label;
      EXPECT_DOUBLE_EQ(t["og"][label]["seconds"][c].get<double>(), 8.0 * og / 0.25e6);
    }
    // Ground truth: the voxels (lattice at 0) any of the room's 12 triangles overlaps, brute force.
    const auto on_surface = [&](std::uint64_t packed) {
      const auto k = speleo::baselines::unpack_key(packed);
      const Eigen::Vector3d lo = Eigen::Vector3d(k.x(), k.y(), k.z()) * res;
      for (std::size_t tr = 0; tr < world.mesh.triangle_count(); ++tr) {
        if (speleo::sim::triangle_box_overlap(lo, lo + Eigen::Vector3d::Constant(res),
                                              world.mesh.corner(tr, 0), world.mesh.corner(tr, 1),
                                              world.mesh.corner(tr, 2)))
          return true;
      }
      return false;
    };
    const auto expect_scores = [&](const json& f, const speleo::baselines::VoxelSet& p, const char* what) {
      std::size_t truth = 0, found = 0, correct = 0;
      for (std::uint64_t k : seen.keys) {
        if (!on_surface(k)) continue;
        ++truth;
        if (std::binary_search(p.keys.begin(), p.keys.end(), k)) ++found;
      }
      for (std::uint64_t k : p.keys) correct += on_surface(k) ? 1 : 0;
      EXPECT_EQ(f["predicted"].get<std::size_t>(), p.size()) << what << " " << label;
      EXPECT_EQ(f["on_surface"].get<std::size_t>(), correct) << what << " " << label;
      EXPECT_EQ(f["truth"].get<std::size_t>(), truth) << what << " " << label;
      EXPECT_EQ(f["found"].get<std::size_t>(), found) << what << " " << label;
      EXPECT_GT(truth, 100u);
    };
    expect_scores(t["og"][label]["fidelity"], predicted, "OG");
    // OM is scored from its own trees; octomap's trees of the test are the oracle.
    expect_scores(t["om"][label]["fidelity"], om_predicted, "OM");
    const json& om_row = t["om"][label];
    EXPECT_EQ(om_row["tree"], res >= std::stod(om_insert_min) ? "insertPointCloud" : "change sets");
    EXPECT_EQ(om_row["occupancy_equals_og"].get<bool>(), om_predicted.keys == predicted.keys) << label;
    EXPECT_EQ(om_row["tree_stream_bytes"].get<std::uint64_t>(), om) << label;
    const json& g = t["gmm"]["fidelity"][label];
    EXPECT_GT(g["f1"].get<double>(), 0.2);
    EXPECT_LE(g["f1"].get<double>(), 1.0);
  }
  // GMM: one keyframe per robot, each 40 K + 28 bytes (K kept <= 8).
  const auto gmm_bytes = t["gmm"]["bytes"][3].get<std::uint64_t>();
  EXPECT_EQ(t["gmm"]["messages"].get<int>(), 2);
  EXPECT_EQ((gmm_bytes - 2 * 28) % 40, 0u);
  EXPECT_LE(gmm_bytes, 2u * (40 * 8 + 28));
  EXPECT_LT(t["gmm"]["bytes_compact"][3].get<std::uint64_t>(), gmm_bytes);
}

/// A run folder that is not a whole mission run is refused before the flight, naming the file and field.
TEST(EvaluateMission, RefusesABrokenRunFolderNamingTheFileAndField) {
  ScratchDir dir;
  write_room(dir / "room.obj");
  speleo::test::write_file(dir / "still.yaml", still_mission());
  const auto run_dir = dir / "run";
  std::filesystem::create_directories(run_dir / "mothership");
  const auto evaluate = [&] {
    return run_command({bench(), "evaluate", "--mission", (dir / "still.yaml").string(), "--run",
                        run_dir.string(), "--output", (dir / "out").string(), "--quiet"});
  };
  auto r = evaluate();
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("mission.json"), std::string::npos) << r.output;
  speleo::test::write_file(run_dir / "mission.json", R"({"robots": [{"id": 1}]})");
  speleo::test::write_file(run_dir / "mothership" / "summary.json", R"({"baseline": {"method": 3}})");
  std::filesystem::create_directories(run_dir / "robots" / "1");
  speleo::test::write_file(
      run_dir / "robots" / "1" / "stats.json",
      R"({"method": "og", "bytes_published": 10, "baseline": {"change_sets_published": 1}})");
  r = evaluate();
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("baseline.chunks_published: missing"), std::string::npos) << r.output;
  speleo::test::write_file(run_dir / "robots" / "1" / "stats.json",
                           R"({"method": "og", "bytes_published": 10, "baseline": {"change_sets_published": 1,
                               "chunks_published": 1}})");
  r = evaluate();
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("summary.json: baseline.method: wrong type"), std::string::npos) << r.output;
  speleo::test::write_file(run_dir / "mothership" / "summary.json",
                           R"({"baseline": {"method": "og", "resolution": 0.1, "bytes_received": 10}})");
  speleo::test::write_file(run_dir / "mothership" / "baseline_occupied_keys.csv", "map,x,y,z\nfused,1,2\n");
  r = evaluate();
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("baseline_occupied_keys.csv: row 2"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "mission_table.json"));
}

INSTANTIATE_TEST_SUITE_P(OmTrees, EvaluateMissionOracles, ::testing::Values("0.05", "0.15"));

TEST(EvaluateMission, SameSeedSameFilesAndCumulativeBytesGrow) {
  ScratchDir dir;
  write_room(dir / "room.obj");
  std::string m = still_mission("true");
  // A moving robot 1 (two waypoints) so that the checkpoints differ.
  const std::string from = "waypoints: [[0.5, 0, 1, 0]]";
  m.replace(m.find(from), from.size(), "waypoints: [[0.5, 0, 1, 0], [2.5, 0.5, 1, 0.5]]");
  speleo::test::write_file(dir / "moving.yaml", m);
  std::string first;
  for (int run = 0; run < 2; ++run) {
    const auto out = dir / ("out" + std::to_string(run));
    const auto r = run_command({bench(), "evaluate", "--mission", (dir / "moving.yaml").string(), "--output",
                                out.string(), "--resolutions", "0.2", "--quiet"});
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string text = read_file(out / "mission_table.json");
    if (run == 0) {
      first = text;
      const json t = json::parse(text);
      EXPECT_GT(t["flight_s"].get<double>(), 0.5);
      for (const json* s : {&t["gmm"]["bytes"], &t["og"]["0.2"]["bytes"], &t["om"]["0.2"]["bytes"]}) {
        for (int c = 1; c < 4; ++c) EXPECT_LE((*s)[c - 1].get<std::uint64_t>(), (*s)[c].get<std::uint64_t>());
        EXPECT_LT((*s)[0].get<std::uint64_t>(), (*s)[3].get<std::uint64_t>());
      }
    } else {
      EXPECT_EQ(text, first) << "same seed, different numbers";
    }
  }
}

TEST(EvaluateMission, RefusesMissionsItCannotSimulateNamingTheField) {
  ScratchDir dir;
  std::string m = still_mission();
  const std::string from = "{kind: flight, rate_hz: 10, waypoints: [[0.5, 0, 1, 0]]}";
  m.replace(m.find(from), from.size(), "{kind: tum, folder: .}");
  speleo::test::write_file(dir / "tum.yaml", m);
  auto r = run_command({bench(), "evaluate", "--mission", (dir / "tum.yaml").string(), "--output",
                        (dir / "out").string(), "--quiet"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("robots[0].input.kind"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "mission_table.json"));
  r = run_command({bench(), "evaluate", "--mission", (dir / "missing.yaml").string(), "--output",
                   (dir / "out").string(), "--quiet"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;
}

}  // namespace
