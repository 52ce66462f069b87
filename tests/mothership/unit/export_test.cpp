/// @file export_test.cpp
/// @brief map.sgmm round trip, the export folder (read back with OctoMap's and our own readers), options.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "speleo/io/gmm_json.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/mothership/exporter.hpp"
#include "speleo/mothership/map_codec.hpp"
#include "test_env.hpp"

namespace speleo::mothership {
namespace {

gmm::GaussianMixture random_map(std::size_t k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f), w(0.5f, 2.0f);
  std::vector<gmm::Gaussian> gs;
  for (std::size_t i = 0; i < k; ++i) {
    gmm::Gaussian g;
    g.weight = w(rng);
    g.mean = Eigen::Vector3f(u(rng), u(rng), 0.1f * u(rng));
    g.cov = Eigen::Vector3f(0.02f, 0.01f, 0.001f).asDiagonal();
    gs.push_back(g);
  }
  gmm::GaussianMixture m(gs, 123456);
  m.normalise_weights();
  return m;
}

TEST(MapCodecTest, RoundTripsAcrossBlocks) {
  const gmm::GaussianMixture map = random_map(7000, 1);  // three blocks
  const std::vector<std::uint8_t> bytes = encode_map_sgmm(map);
  EXPECT_EQ(bytes.size(), 16u + 3u * (8u + 68u) + 17u * 7000u);
  const MapDecodeResult back = decode_map_sgmm(bytes);
  ASSERT_TRUE(back.ok()) << back.error;
  ASSERT_EQ(back.value->size(), 7000u);
  EXPECT_TRUE(back.value->validate().empty());
  // Components come back reordered (spatial blocks): match each by its nearest mean.
  double total_weight_error = 0.0;
  for (const gmm::Gaussian& g : map.components()) {
    double best = 1e9;
    const gmm::Gaussian* match = nullptr;
    for (const gmm::Gaussian& h : back.value->components()) {
      const double d = (g.mean - h.mean).norm();
      if (d < best) best = d, match = &h;
    }
    EXPECT_LT(best, 2e-3);  // 16-bit means over a <= 40 m block box
    total_weight_error += std::abs(match->weight - g.weight);
  }
  EXPECT_LT(total_weight_error, 1e-3);
  std::vector<std::uint8_t> bad = bytes;
  bad.resize(bad.size() - 5);
  EXPECT_FALSE(decode_map_sgmm(bad).ok());
  bad = bytes;
  bad[0] = 'X';
  EXPECT_FALSE(decode_map_sgmm(bad).ok());
}

TEST(ExporterTest, WritesEveryFileReadableByItsReader) {
  test::ScratchDir dir;
  MothershipOptions o;
  o.mission = "unit";
  o.output_dir = dir / "mothership";
  o.robots = {{1, geometry::Pose()}, {2, geometry::Pose()}};
  o.exports.ply_points = 5000;
  FusionCore core(o, {});
  // Two robots, each a wall seen from 2 m away.
  for (std::uint32_t r = 1; r <= 2; ++r) {
    std::vector<gmm::Gaussian> gs;
    for (int i = 0; i < 100; ++i) {
      gmm::Gaussian g;
      g.weight = 0.01f;
      g.mean = Eigen::Vector3f(2.0f, 0.2f * static_cast<float>(i % 10),
                               0.2f * static_cast<float>(i / 10) + 4.0f * (r - 1));
      g.cov = Eigen::Vector3f(0.0004f, 0.01f, 0.01f).asDiagonal();
      gs.push_back(g);
    }
    IncomingKeyframe kf;
    kf.robot_id = r;
    kf.bytes = 4100;
    kf.keyframe = gmm::KeyframeGmm{gmm::GaussianMixture(gs, 20000),
                                   geometry::Pose::from_xyz_rpy(0, 1, 1 + 4.0 * (r - 1), 0, 0, 0)};
    ASSERT_EQ(core.offer(kf).outcome, Outcome::kFused);
  }
  IncomingKeyframe unknown;
  unknown.robot_id = 9;
  (void)core.offer(unknown);
  Exporter ex(o);
  ServiceState state;
  state.trajectories[1] = {{5, Eigen::Vector3f(0, 1, 1)}, {6, Eigen::Vector3f(0.5f, 1, 1)}};
  state.deadline_misses[2] = 3;
  ex.write_all(core.snapshot(), state, 1.0, 42);
  ex.write_all(core.snapshot(), state, 2.0, 43);

  const auto out = o.output_dir;
  const gmm::KeyframeGmm json = io::read_map_json(out / "map.json");
  EXPECT_EQ(json.mixture.size(), 200u);
  const std::string sgmm = test::read_file(out / "map.sgmm");
  const MapDecodeResult dec =
      decode_map_sgmm({reinterpret_cast<const std::uint8_t*>(sgmm.data()), sgmm.size()});
  ASSERT_TRUE(dec.ok()) << dec.error;
  EXPECT_EQ(dec.value->size(), 200u);

  const std::string ply = test::read_file(out / "map.ply");
  EXPECT_NE(ply.find("element vertex 5000\n"), std::string::npos);
  EXPECT_NE(ply.find("property int robot\n"), std::string::npos);
  const std::size_t body = ply.find("end_header\n") + 11;
  EXPECT_EQ(ply.size() - body, 5000u * 19u);
  std::set<int> robots;
  for (std::size_t i = 0; i < 5000; ++i) {
    std::int32_t r = 0;
    std::memcpy(&r, ply.data() + body + i * 19 + 15, 4);
    robots.insert(r);
  }
  EXPECT_EQ(robots, (std::set<int>{1, 2}));

  octomap::OcTree tree(0.1);
  std::ifstream bt(out / "map.bt", std::ios::binary);
  ASSERT_TRUE(tree.readBinary(bt));
  EXPECT_DOUBLE_EQ(tree.getResolution(), o.exports.octomap_resolution);
  const octomap::OcTreeNode* wall = tree.search(2.05, 0.9, 0.9);
  ASSERT_NE(wall, nullptr);
  EXPECT_TRUE(tree.isNodeOccupied(wall));
  const octomap::OcTreeNode* air = tree.search(1.0, 0.9, 0.9);
  ASSERT_NE(air, nullptr);
  EXPECT_FALSE(tree.isNodeOccupied(air));

  const std::string csv = test::read_file(out / "robots.csv");
  EXPECT_EQ(csv.rfind("t_s,robot_id,keyframes,bytes,rate_bps,deadline_misses\n", 0), 0u);
  EXPECT_NE(csv.find("1.000,2,1,4100,32800.0,3\n"), std::string::npos) << csv;  // 4100 B in 1 s
  EXPECT_NE(csv.find("2.000,2,1,4100,0.0,3\n"), std::string::npos) << csv;
  EXPECT_EQ(test::read_file(out / "trajectories.csv"),
            "robot_id,stamp_ns,x,y,z\n1,5,0.0000,1.0000,1.0000\n1,6,0.5000,1.0000,1.0000\n");

  const nlohmann::json s = nlohmann::json::parse(test::read_file(out / "summary.json"));
  EXPECT_EQ(s["mission"], "unit");
  EXPECT_EQ(s["stamp_ns"], 43);
  EXPECT_EQ(s["components"], 200);
  EXPECT_EQ(s["keyframes"], 2);
  EXPECT_NEAR(s["bbox"]["min"][0].get<double>(), 2.0, 1e-6);
  ASSERT_EQ(s["robots"].size(), 3u);
  for (const auto& r : s["robots"]) {
    if (r["robot_id"] == 9) {
      EXPECT_EQ(r["keyframes_rejected"], 1);
      EXPECT_EQ(r["rejected_by_reason"]["unknown_robot"], 1);
    } else {
      EXPECT_EQ(r["keyframes_fused"], 1);
      EXPECT_EQ(r["bytes_received"], 4100);
    }
  }
  for (const auto& e : std::filesystem::directory_iterator(out))  // nothing half-written left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(OptionsTest, LoadsAndNamesBadFields) {
  test::ScratchDir dir;
  test::write_file(
      dir / "ok.yaml",
      "mission: m\noutput_dir: out\nrobots:\n  - {id: 1, start_transform: [1, 2, 3, 0, 0, 0.5]}\n"
      "reduction: {max_divergence: 0.05}\nexports: {period_s: 2}\ndds: {domain_id: 61}\n");
  const MothershipOptions o = load_mothership_options(dir / "ok.yaml");
  EXPECT_EQ(o.mission, "m");
  EXPECT_EQ(o.output_dir, dir / "out");
  ASSERT_EQ(o.robots.size(), 1u);
  EXPECT_NEAR(o.robots[0].start_transform.translation().y(), 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(o.reduction.max_divergence, 0.05);
  EXPECT_DOUBLE_EQ(o.exports.period_s, 2.0);
  EXPECT_EQ(o.dds.domain_id, 61u);
  EXPECT_DOUBLE_EQ(o.dds.stall_timeout_s, 10.0);  // the stall watch is on unless a config turns it off
  test::write_file(dir / "off.yaml", "dds: {stall_timeout_s: 0}\n");
  EXPECT_DOUBLE_EQ(load_mothership_options(dir / "off.yaml").dds.stall_timeout_s, 0.0);
  const auto fails_with = [&](const std::string& yaml, const std::string& field) {
    test::write_file(dir / "bad.yaml", yaml);
    try {
      (void)load_mothership_options(dir / "bad.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const io::ReadError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  };
  fails_with("reduction: {max_divergence: -1}\n", "reduction.max_divergence");
  fails_with("exports: {period_s: 0}\n", "exports.period_s");
  fails_with(
      "robots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0]}\n  - {id: 1, start_transform: [0, 0, 0, 0, "
      "0, 0]}\n",
      "robots[1].id");
  fails_with("keyframes: {max_components: 5000}\n", "keyframes.max_components");
  fails_with("dds: {transport: tcp}\n", "dds.transport");
  fails_with("dds: {stall_timeout_s: -1}\n", "dds.stall_timeout_s");
  fails_with("exprots: {}\n", "exprots");
  fails_with("exports: {[1, 2]: 3}\n", "exports: a key that is not a name");  // found by fuzzing
}

}  // namespace
}  // namespace speleo::mothership
