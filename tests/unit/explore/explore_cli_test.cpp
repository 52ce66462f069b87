// speleo-bench explore as a subprocess: the exact shape of time_to_coverage.json, its agreement with the
// per-trial CSVs (recomputed here), the plots, and the modes it leaves to speleo-mission.
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

std::set<std::string> keys_of(const json& j) {
  std::set<std::string> out;
  for (const auto& [k, v] : j.items()) out.insert(k);
  return out;
}

/// (time, coverage) columns of a trial CSV.
std::vector<std::pair<double, double>> read_curve(const std::filesystem::path& path) {
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("time_s,coverage,robot0_sent_bytes,robot0_received_bytes", 0), 0u) << line;
  std::vector<std::pair<double, double>> out;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::string t, c;
    std::getline(cells, t, ',');
    std::getline(cells, c, ',');
    out.emplace_back(std::stod(t), std::stod(c));
  }
  return out;
}

TEST(ExploreCli, WritesTimeToCoverageInTheIssuesShape) {
  ScratchDir dir;
  const auto r = run_command({bench(),
                              "explore",
                              "--robots",
                              "2",
                              "--method",
                              "gmm,og",
                              "--rate",
                              "0.25,unlimited",
                              "--trials",
                              "2",
                              "--duration",
                              "6",
                              "--mode",
                              "fast",
                              "--seed",
                              "3",
                              "--budget",
                              "10",
                              "--world",
                              "procedural:seed=3,length=60,branches=1,chambers=0",
                              "--truth-resolution",
                              "0.4",
                              "--quiet",
                              "--output",
                              dir.path().string()},
                             600);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json ttc = json::parse(read_file(dir.path() / "time_to_coverage.json"));
  const json summary = json::parse(read_file(dir.path() / "summary.json"));
  ASSERT_EQ(keys_of(ttc), (std::set<std::string>{"gmm", "og"}));
  for (const char* method : {"gmm", "og"}) {
    ASSERT_EQ(keys_of(ttc[method]), (std::set<std::string>{"0.25", "unlimited"})) << method;
    for (const auto& [rate, levels] : ttc[method].items()) {
      ASSERT_EQ(keys_of(levels), (std::set<std::string>{"25", "50", "75", "85"}));
      // Oracle: recompute from the CSVs (first crossing, linear interpolation, unreached = duration).
      std::vector<std::vector<std::pair<double, double>>> curves;
      for (int k = 1; k <= 2; ++k) {
        const auto csv = dir.path() / "trials" /
                         (std::string(method) + "_" + rate + "_trial" + std::to_string(k) + ".csv");
        curves.push_back(read_curve(csv));
        ASSERT_NEAR(curves.back().back().first, 6.0, 1e-9);
      }
      for (const auto& [level, v] : levels.items()) {
        ASSERT_EQ(keys_of(v), (std::set<std::string>{"mean", "ci95"}));
        ASSERT_TRUE(v["mean"].is_number());
        ASSERT_TRUE(v["ci95"].is_number());
        const double target = std::stod(level) / 100.0;
        std::vector<double> times;
        for (const auto& c : curves) {
          double t = 6.0;
          for (std::size_t i = 0; i < c.size(); ++i) {
            if (c[i].second < target) continue;
            t = i == 0 ? c[0].first
                       : c[i - 1].first + (target - c[i - 1].second) / (c[i].second - c[i - 1].second) *
                                              (c[i].first - c[i - 1].first);
            break;
          }
          times.push_back(t);
        }
        // CSV coverage has 6 decimals: allow for that in the interpolation.
        EXPECT_NEAR(v["mean"].get<double>(), 0.5 * (times[0] + times[1]), 1e-3)
            << method << " " << rate << " " << level;
        EXPECT_NEAR(v["ci95"].get<double>(), 12.706 * std::abs(times[0] - times[1]) / 2.0, 1e-2);
      }
    }
  }
  for (const char* png : {"coverage_gmm_0.25.png", "coverage_og_unlimited.png", "data_gmm_0.25.png",
                          "data_og_0.25.png", "coverage_mean.png"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir.path() / "plots" / png)) << png;
  }
  ASSERT_EQ(summary["configurations"].size(), 4u);
  for (const json& c : summary["configurations"]) {
    for (const json& t : c["trials"]) {
      EXPECT_EQ(t["cave_collisions"], 0) << c["method"] << " " << c["rate"];
      EXPECT_EQ(t["robot_collisions"], 0);
    }
  }
}

TEST(ExploreCli, DdsAndTcModesRefuseBadOptionsBeforeStartingAnything) {
  ScratchDir dir;
  const auto tc = run_command(
      {bench(), "explore", "--mode", "tc", "--netns-prefix", "Bad-Prefix", "--output", dir.path().string()});
  EXPECT_EQ(tc.exit_code, 2) << tc.output;
  EXPECT_NE(tc.output.find("--netns-prefix"), std::string::npos) << tc.output;
  const auto subnet = run_command(
      {bench(), "explore", "--mode", "tc", "--netns-subnet", "10.77", "--output", dir.path().string()});
  EXPECT_EQ(subnet.exit_code, 2) << subnet.output;
  EXPECT_NE(subnet.output.find("--netns-subnet"), std::string::npos) << subnet.output;
  const auto dds =
      run_command({bench(), "explore", "--mode", "dds", "--method", "om", "--output", dir.path().string()});
  EXPECT_EQ(dds.exit_code, 2) << dds.output;
  EXPECT_NE(dds.output.find("'om'"), std::string::npos) << dds.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "runs"));
  const auto bad = run_command({bench(), "explore", "--rate", "fast", "--output", dir.path().string()});
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--rate"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "time_to_coverage.json"));
}

}  // namespace
