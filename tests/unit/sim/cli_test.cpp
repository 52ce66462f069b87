// speleo-sim end to end: commands, outputs checked against independent computations, bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>

#include "brute_force_ray.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/mesh_loader.hpp"
#include "speleo/sim/procedural_cave.hpp"
#include "speleo/sim/tum_dataset.hpp"
#include "test_env.hpp"

namespace speleo::sim {
namespace {

using oracle::brute_force;

const std::string kSmallCave = "procedural:seed=2,length=40,branches=0,chambers=0";

std::string sim_binary() {
  return (test::binary_dir() / "tools/speleo-sim").string();
}

test::CommandResult sim(std::vector<std::string> args) {
  args.insert(args.begin(), sim_binary());
  return test::run_command(args);
}

/// Rendered PNG pixels vs the brute-force oracle, within 1 mm plus the PNG's rounding.
void expect_png_matches_mesh(const std::filesystem::path& png, double scale, const TriangleMesh& mesh,
                             const geometry::Pose& body, const sensors::CameraIntrinsics& k, int samples) {
  const sensors::DepthImage img = io::read_depth_png(png, scale);
  ASSERT_EQ(img.width, k.width);
  ASSERT_EQ(img.height, k.height);
  const geometry::Pose optical = DepthCamera::optical_pose(body);
  std::mt19937 rng(9);
  int compared = 0;
  for (int s = 0; s < samples; ++s) {
    const int u = static_cast<int>(rng() % static_cast<unsigned>(k.width));
    const int v = static_cast<int>(rng() % static_cast<unsigned>(k.height));
    const auto t =
        brute_force(mesh, optical.translation(),
                    optical.rotation() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0));
    if (!t || *t > k.max_range || *t < k.min_range) {
      EXPECT_EQ(img.at(u, v), 0.0f) << u << "," << v;
      continue;
    }
    EXPECT_NEAR(img.at(u, v), *t, 1e-3 + 0.5 / scale) << u << "," << v;
    ++compared;
  }
  EXPECT_GT(compared, samples / 2);
}

void expect_failure(const test::CommandResult& r, const std::vector<std::string>& parts,
                    const std::filesystem::path& not_written) {
  EXPECT_NE(r.exit_code, 0) << r.output;
  for (const auto& p : parts)
    EXPECT_NE(r.output.find(p), std::string::npos) << "'" << p << "' not in: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(not_written)) << not_written;
}

TEST(SpeleoSimCli, RenderMatchesBruteForceInTheProceduralCave) {
  test::ScratchDir dir;
  const World w = load_world(kSmallCave);
  const Eigen::Vector3d p = w.interior_points[5];
  std::ostringstream pose;
  pose << p.x() << "," << p.y() << "," << p.z() << ",0,0.1,0.3";
  const auto r = sim({"render", "--world", kSmallCave, "--pose=" + pose.str(), "--size", "160x120",
                      "--max-range", "20", "--depth-scale", "1000", "--output", (dir / "d.png").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  sensors::CameraIntrinsics k;
  k.width = 160;
  k.height = 120;
  k.fx = 525.0 / 4;
  k.fy = 525.0 / 4;
  k.cx = 319.5 / 4;
  k.cy = 239.5 / 4;
  k.max_range = 20;
  expect_png_matches_mesh(dir / "d.png", 1000.0, w.mesh,
                          geometry::Pose::from_xyz_rpy(p.x(), p.y(), p.z(), 0, 0.1, 0.3), k, 300);
}

TEST(SpeleoSimCli, RenderCaveStraightWithCustomCamera) {
  SPELEO_REQUIRE_DATA(path, "caves/subt_cave_straight/cave_straight.dae");
  test::ScratchDir dir;
  const auto r = sim({"render", "--world", path.string(), "--pose=-9,0.5,1.5,0,0.05,-0.1", "--camera",
                      "200,210,99.5,60", "--size", "200x120", "--max-range", "12", "--depth-scale", "5000",
                      "--output", (dir / "d.png").string(), "--cloud", (dir / "c.ply").string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "c.ply"));
  sensors::CameraIntrinsics k{200, 210, 99.5, 60, 200, 120, 0.1, 12};
  expect_png_matches_mesh(dir / "d.png", 5000.0, load_mesh(path),
                          geometry::Pose::from_xyz_rpy(-9, 0.5, 1.5, 0, 0.05, -0.1), k, 150);
}

TEST(SpeleoSimCli, RenderRejectsBadInputAndWritesNothing) {
  test::ScratchDir dir;
  const auto out = dir / "d.png";
  expect_failure(sim({"render", "--world", kSmallCave, "--pose", "1,2,3,4,5", "--output", out.string()}),
                 {"--pose", "got 5"}, out);
  test::write_file(dir / "broken.world", "<sdf><world name='w'><model name='m'></world>");
  expect_failure(sim({"render", "--world", (dir / "broken.world").string(), "--pose", "0,0,0,0,0,0",
                      "--output", out.string()}),
                 {(dir / "broken.world").string(), "XML"}, out);
  test::write_file(dir / "empty.world", "<sdf version='1.6'><world name='w'><light name='l'/></world></sdf>");
  expect_failure(sim({"render", "--world", (dir / "empty.world").string(), "--pose", "0,0,0,0,0,0",
                      "--output", out.string()}),
                 {"empty.world", "no geometry"}, out);
  test::write_file(
      dir / "five.world",
      "<sdf version='1.6'><world name='w'><model name='tile'><pose>1 2 3 4 5</pose><link name='l'>"
      "<visual name='v'><geometry><box><size>1 1 1</size></box></geometry></visual></link></model>"
      "</world></sdf>");
  expect_failure(sim({"render", "--world", (dir / "five.world").string(), "--pose", "0,0,0,0,0,0", "--output",
                      out.string()}),
                 {"five.world", "model 'tile'/pose", "got 5"}, out);
  test::write_file(dir / "mesh.obj", "this is not a mesh\n");
  expect_failure(sim({"render", "--world", (dir / "mesh.obj").string(), "--pose", "0,0,0,0,0,0", "--output",
                      out.string()}),
                 {"mesh.obj", "mesh"}, out);
  expect_failure(sim({"render", "--world", kSmallCave, "--pose", "0,0,0,0,0,0", "--max-range", "20",
                      "--depth-scale", "5000", "--output", out.string()}),
                 {"--depth-scale"}, out);
  expect_failure(
      sim({"render", "--world", "procedural:seed=-1", "--pose", "0,0,0,0,0,0", "--output", out.string()}),
      {"procedural", "seed"}, out);
}

TEST(SpeleoSimCli, InfoOnCaveWorld1) {
  SPELEO_REQUIRE_DATA(path, "caves/ltu_cave_world/cave_world1.world");
  const auto strict = sim({"info", "--world", path.string()});
  EXPECT_NE(strict.exit_code, 0);
  EXPECT_NE(strict.output.find("cave_tile_2_1"), std::string::npos) << strict.output;
  const auto r = sim({"info", "--world", path.string(), "--skip-missing", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["triangles"], 5333);
  EXPECT_EQ(j["models_missing"], nlohmann::json::array({"cave_tile_2_1"}));
  EXPECT_EQ(j["models_loaded"], 33);
  EXPECT_NEAR(j["bounds"]["min"][0].get<double>(), -77.0, 0.5);
  EXPECT_NEAR(j["bounds"]["max"][1].get<double>(), 71.0, 0.5);
  EXPECT_NEAR(j["bounds"]["max"][2].get<double>(), 30.0, 0.5);
  const auto text = sim({"info", "--world", path.string(), "--skip-missing"});
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.output.find("missing:    cave_tile_2_1"), std::string::npos) << text.output;
}

TEST(SpeleoSimCli, InfoOnCaveStraight) {
  SPELEO_REQUIRE_DATA(path, "caves/subt_cave_straight/cave_straight.dae");
  const auto r = sim({"info", "--world", path.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["triangles"], 25428);
  const double expect_min[3] = {-13.27, -3.74, -0.75}, expect_max[3] = {13.18, 3.74, 4.05};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(j["bounds"]["min"][i].get<double>(), expect_min[i], 0.01);
    EXPECT_NEAR(j["bounds"]["max"][i].get<double>(), expect_max[i], 0.01);
  }
}

/// PNG width and height from the IHDR chunk.
std::pair<int, int> png_size(const std::filesystem::path& p) {
  const std::string b = test::read_file(p);
  EXPECT_EQ(b.substr(1, 3), "PNG");
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(b[at]) << 24) | (static_cast<unsigned char>(b[at + 1]) << 16) |
           (static_cast<unsigned char>(b[at + 2]) << 8) | static_cast<unsigned char>(b[at + 3]);
  };
  return {static_cast<int>(be32(16)), static_cast<int>(be32(20))};
}

TEST(SpeleoSimCli, FlyWritesATumDatasetAndMapDrawsIt) {
  test::ScratchDir dir;
  const World w = load_world(kSmallCave);
  // Waypoints along the centreline.
  std::ostringstream yaml;
  yaml << "waypoints:\n";
  for (std::size_t i = 2; i < 12; i += 3) {
    const auto& p = w.interior_points[i];
    yaml << "  - [" << p.x() << ", " << p.y() << ", " << p.z() << "]\n";
  }
  test::write_file(dir / "wp.yaml", yaml.str());
  const auto ds_dir = dir / "flight";
  const auto r = sim({"fly", "--world", kSmallCave, "--waypoints", (dir / "wp.yaml").string(), "--rate", "4",
                      "--size", "80x60", "--output", ds_dir.string()});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TumDataset ds = read_tum_dataset(ds_dir);
  ASSERT_GT(ds.frames.size(), 5u);
  EXPECT_EQ(ds.intrinsics.width, 80);
  EXPECT_EQ(ds.depth_scale, 5000.0);
  for (std::size_t i = 1; i < ds.frames.size(); ++i) {
    ASSERT_TRUE(ds.frames[i].pose && ds.frames[i - 1].pose);
    const double dt = ds.frames[i].timestamp - ds.frames[i - 1].timestamp;
    const Eigen::Vector3d d = ds.frames[i].pose->translation() - ds.frames[i - 1].pose->translation();
    EXPECT_LE(d.head<2>().norm() / dt, 2.0 + 1e-3);
    EXPECT_LE(std::abs(d.z()) / dt, 0.25 + 1e-3);
    EXPECT_LE(ds.frames[i].pose->angle_to(*ds.frames[i - 1].pose) / dt, 0.5 + 1e-3);
  }
  // A middle frame against the oracle (groundtruth.txt holds the optical pose).
  const std::size_t mid = ds.frames.size() / 2;
  expect_png_matches_mesh(ds.frames[mid].depth_file, ds.depth_scale, w.mesh,
                          DepthCamera::body_pose(*ds.frames[mid].pose), ds.intrinsics, 80);
  // The folder exists now: a second run refuses unless --force.
  const auto again = sim(
      {"fly", "--world", kSmallCave, "--waypoints", (dir / "wp.yaml").string(), "--output", ds_dir.string()});
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("already exists"), std::string::npos) << again.output;
  // Bad waypoints: error naming the field, nothing written.
  test::write_file(dir / "bad.yaml", "waypoints:\n  - [0, 0]\n");
  expect_failure(sim({"fly", "--world", kSmallCave, "--waypoints", (dir / "bad.yaml").string(), "--output",
                      (dir / "bad_flight").string()}),
                 {"bad.yaml", "waypoints[0]"}, dir / "bad_flight");

  const auto m = sim({"map", "--world", kSmallCave, "--output", (dir / "top.png").string(), "--flight",
                      ds_dir.string(), "--resolution", "0.1"});
  ASSERT_EQ(m.exit_code, 0) << m.output;
  const auto [width, height] = png_size(dir / "top.png");
  const Aabb b = w.mesh.bounds();
  EXPECT_EQ(width, static_cast<int>(std::ceil((b.size().x() + 2.0) / 0.1)));
  EXPECT_EQ(height, static_cast<int>(std::ceil((b.size().y() + 2.0) / 0.1)));
}

TEST(SpeleoSimCli, BenchAndTruthPrintJson) {
  const auto b = sim({"bench", "--world", kSmallCave, "--frames", "5", "--json"});
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const auto j = nlohmann::json::parse(b.output);
  EXPECT_EQ(j["width"], 320);
  EXPECT_EQ(j["height"], 240);
  EXPECT_EQ(j["frames"], 5);
  EXPECT_EQ(j["threads"], 1);
  EXPECT_GT(j["frames_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["valid_pixel_fraction"].get<double>(), 0.5);  // views from inside the cave
  const auto t = sim({"truth", "--world", kSmallCave, "--resolution", "0.4", "--json"});
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const auto jt = nlohmann::json::parse(t.output);
  EXPECT_GT(jt["free_voxels"].get<int>(), 100);
  EXPECT_GT(jt["occupied_voxels"].get<int>(), 100);
}

}  // namespace
}  // namespace speleo::sim
