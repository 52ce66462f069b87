// speleo-bench evaluate as a subprocess: JSON shape, determinism, the issue's targets on real data.
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "speleo/io/ply_writer.hpp"
#include "test_env.hpp"

namespace {

using nlohmann::json;
using speleo::test::binary_dir;
using speleo::test::read_file;
using speleo::test::run_command;
using speleo::test::ScratchDir;

const std::set<std::string> kLabels = {"0.025", "0.05", "0.1"};

std::string bench() {
  return (binary_dir() / "tools" / "speleo-bench").string();
}

/// The inside of a room corner seen from the origin: a back wall, a floor and a side wall (noisy).
void write_synthetic_scan(const std::filesystem::path& path) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> n(0.0f, 0.004f);
  speleo::sensors::PointCloud cloud;
  for (int i = 0; i < 1500; ++i) cloud.emplace_back(u(rng), 0.6f * u(rng), 2.0f + n(rng));         // wall
  for (int i = 0; i < 1000; ++i) cloud.emplace_back(u(rng), 0.6f + n(rng), 1.5f + 0.5f * u(rng));  // floor
  for (int i = 0; i < 800; ++i)
    cloud.emplace_back(-1.0f + n(rng), 0.6f * u(rng), 1.5f + 0.5f * u(rng));  // side
  speleo::io::write_ply(path, cloud);
}

std::set<std::string> keys_of(const json& j) {
  std::set<std::string> out;
  for (const auto& [k, v] : j.items()) out.insert(k);
  return out;
}

/// The issue's shape: gmm {components, bytes, bytes_compact, f1 {labels}}, og/om {label: {bytes, f1}}.
void expect_memory_table_shape(const json& t) {
  ASSERT_TRUE(t.is_object());
  for (const char* k : {"gmm", "og", "om"}) ASSERT_TRUE(t.contains(k) && t[k].is_object()) << k;
  const json& g = t["gmm"];
  for (const char* k : {"components", "bytes", "bytes_compact"})
    ASSERT_TRUE(g.contains(k) && g[k].is_number_unsigned()) << k;
  ASSERT_TRUE(g["f1"].is_object());
  EXPECT_EQ(keys_of(g["f1"]), kLabels);
  for (const auto& [k, v] : g["f1"].items()) EXPECT_TRUE(v.is_number_float()) << k;
  for (const char* m : {"og", "om"}) {
    EXPECT_EQ(keys_of(t[m]), kLabels) << m;
    for (const auto& [k, v] : t[m].items()) {
      ASSERT_TRUE(v.contains("bytes") && v["bytes"].is_number_unsigned()) << m << " " << k;
      ASSERT_TRUE(v.contains("f1") && v["f1"].is_number_float()) << m << " " << k;
      EXPECT_GE(v["f1"].get<double>(), 0.0);
      EXPECT_LE(v["f1"].get<double>(), 1.0);
    }
  }
  const std::size_t k = g["components"].get<std::size_t>();
  EXPECT_EQ(g["bytes"].get<std::size_t>(), 40 * k + 28);
  EXPECT_EQ(g["bytes_compact"].get<std::size_t>(), 68 + 17 * k);
  for (const std::string& l : kLabels) {
    const std::size_t og = t["og"][l]["bytes"].get<std::size_t>();
    EXPECT_EQ((og - 24) % 8, 0u) << l;
    EXPECT_TRUE(t["og"][l]["decoded_exactly"].get<bool>()) << l;
    EXPECT_TRUE(t["om"][l]["decoded_exactly"].get<bool>()) << l;
  }
}

TEST(EvaluateCli, SyntheticScanShapeAndDeterminism) {
  ScratchDir dir;
  write_synthetic_scan(dir / "scan.ply");
  auto run = [&](const std::string& out, const std::string& seed) {
    return run_command({bench(), "evaluate", "--scan", (dir / "scan.ply").string(), "--components", "10",
                        "--sweep", "5", "10", "20", "--seed", seed, "--output", (dir / out).string()});
  };
  const auto first = run("a", "3");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("36/36"), std::string::npos) << "progress bar: " << first.output;
  const json t = json::parse(read_file(dir / "a" / "memory_table.json"));
  expect_memory_table_shape(t);
  EXPECT_EQ(t["gmm"]["components"].get<int>(), 10);
  // The raw-point baselines reproduce the raw-scan truth exactly (same lattice, same end voxels).
  for (const std::string& l : kLabels) {
    EXPECT_DOUBLE_EQ(t["og"][l]["f1"].get<double>(), 1.0) << l;
    EXPECT_DOUBLE_EQ(t["om"][l]["f1"].get<double>(), 1.0) << l;
  }
  EXPECT_GT(t["gmm"]["f1"]["0.1"].get<double>(), 0.2);
  for (const char* f : {"memory_table.md", "curves.json", "run.json", "f1_vs_bytes_0.025.png",
                        "f1_vs_bytes_0.05.png", "f1_vs_bytes_0.1.png", "chamfer_vs_bytes.png"}) {
    const std::string bytes = read_file(dir / "a" / f);
    ASSERT_FALSE(bytes.empty()) << f;
    if (std::string(f).ends_with(".png")) EXPECT_EQ(bytes.substr(1, 3), "PNG") << f;
  }
  EXPECT_EQ(json::parse(read_file(dir / "a" / "curves.json")).size(), 3u);

  // Same seed: the same files to the last digit. Another seed: another GMM.
  const auto second = run("b", "3");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  for (const char* f : {"memory_table.json", "memory_table.md", "curves.json"})
    EXPECT_EQ(read_file(dir / "a" / f), read_file(dir / "b" / f)) << f;
  const auto other = run("c", "4");
  ASSERT_EQ(other.exit_code, 0) << other.output;
  EXPECT_NE(read_file(dir / "a" / "curves.json"), read_file(dir / "c" / "curves.json"));
}

TEST(EvaluateCli, BadInputsFailWithAMessage) {
  ScratchDir dir;
  const auto missing = run_command(
      {bench(), "evaluate", "--scan", (dir / "none.pcd").string(), "--output", (dir / "out").string()});
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("none.pcd"), std::string::npos) << missing.output;
  write_synthetic_scan(dir / "scan.ply");
  const auto too_many = run_command({bench(), "evaluate", "--scan", (dir / "scan.ply").string(),
                                     "--components", "4000", "--output", (dir / "out").string()});
  EXPECT_NE(too_many.exit_code, 0);
  EXPECT_NE(too_many.output.find("4000"), std::string::npos) << too_many.output;
}

TEST(EvaluateCli, RealScanMeetsTheIssueTargets) {
  SPELEO_REQUIRE_DATA(scan, "scans/pcl_office1.pcd");
  ScratchDir dir;
  const auto r = run_command({bench(), "evaluate", "--scan", scan.string(), "--components", "100", "--sweep",
                              "100", "--seed", "1", "--quiet", "--output", (dir / "out").string()},
                             300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json t = json::parse(read_file(dir / "out" / "memory_table.json"));
  expect_memory_table_shape(t);
  const double gmm = t["gmm"]["bytes"].get<double>();
  EXPECT_EQ(t["gmm"]["components"].get<int>(), 100);
  EXPECT_EQ(gmm, 4028.0);
  EXPECT_GE(t["og"]["0.025"]["bytes"].get<double>(), 100.0 * gmm);
  EXPECT_GE(t["om"]["0.025"]["bytes"].get<double>(), 20.0 * gmm);
  // Coarser grids cost fewer bytes; the GMM's F1 at 0.1 m is reported beside the baselines'.
  EXPECT_GT(t["og"]["0.025"]["bytes"].get<double>(), t["og"]["0.1"]["bytes"].get<double>());
  EXPECT_GT(t["om"]["0.025"]["bytes"].get<double>(), t["om"]["0.1"]["bytes"].get<double>());
  const double f1 = t["gmm"]["f1"]["0.1"].get<double>();
  EXPECT_GT(f1, 0.5);
  EXPECT_LE(f1, 1.0);
  EXPECT_GT(t["gmm"]["chamfer"]["symmetric_m"].get<double>(), 0.0);
  EXPECT_LT(t["gmm"]["chamfer"]["symmetric_m"].get<double>(), 0.1);
}

}  // namespace
