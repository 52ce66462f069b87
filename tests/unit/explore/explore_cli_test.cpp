// speleo-bench explore as a subprocess: the exact shape of time_to_coverage.json, its agreement with the
// per-trial CSVs (recomputed here), the plots, and the modes it leaves to speleo-mission.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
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

/// A small fast sweep into @p out: gmm and og at @p rates (Mbit/s list), 10 MCTS iterations, a short cave.
speleo::test::CommandResult small_sweep(const std::filesystem::path& out, int trials, int seed,
                                        const std::string& duration = "8",
                                        const std::string& rates = "0.25") {
  return run_command({bench(),
                      "explore",
                      "--robots",
                      "2",
                      "--method",
                      "gmm,og",
                      "--rate",
                      rates,
                      "--trials",
                      std::to_string(trials),
                      "--duration",
                      duration,
                      "--mode",
                      "fast",
                      "--seed",
                      std::to_string(seed),
                      "--budget",
                      "10",
                      "--world",
                      "procedural:seed=3,length=60,branches=1,chambers=0",
                      "--truth-resolution",
                      "0.4",
                      "--quiet",
                      "--output",
                      out.string()},
                     600);
}

// Oracle: the same sweep run whole. Two halves of it (seeds 3-4 and 5-6), given out of order, merge into
// what the whole sweep wrote: the same levels, trials and CSVs; the paired differences recomputed here.
TEST(ExploreCli, MergedPartsAreTheWholeSweepWithPairedDifferences) {
  ScratchDir dir;
  const auto whole = dir.path() / "whole", a = dir.path() / "a", b = dir.path() / "b", m = dir.path() / "m";
  for (const auto& [out, trials, seed] :
       {std::tuple{whole, 4, 3}, std::tuple{a, 2, 3}, std::tuple{b, 2, 5}}) {
    const auto r = small_sweep(out, trials, seed);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto r = run_command({bench(), "explore-merge", "--output", m.string(), b.string(), a.string()}, 120);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(json::parse(read_file(m / "time_to_coverage.json")),
            json::parse(read_file(whole / "time_to_coverage.json")));
  const json merged = json::parse(read_file(m / "summary.json"));
  const json expected = json::parse(read_file(whole / "summary.json"));
  ASSERT_EQ(merged["configurations"].size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const json& mc = merged["configurations"][c];
    const json& wc = expected["configurations"][c];
    ASSERT_EQ(mc["method"], wc["method"]);
    EXPECT_EQ(mc["trials_reaching_level"], wc["trials_reaching_level"]);
    ASSERT_EQ(mc["trials"].size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(mc["trials"][k]["seed"], wc["trials"][k]["seed"]);
      EXPECT_EQ(mc["trials"][k]["time_to_coverage_s"], wc["trials"][k]["time_to_coverage_s"]);
      EXPECT_EQ(read_file(m / mc["trials"][k]["csv"].get<std::string>()),
                read_file(whole / wc["trials"][k]["csv"].get<std::string>()));
    }
  }
  // GMM - OG per seed, unreached counted at the 8 s duration; t_{0.975, 3} = 3.182.
  const json& pairs = merged["paired_gmm_minus_og"]["0.25"];
  for (const char* level : {"25", "50", "75", "85"}) {
    std::vector<double> d;
    for (std::size_t k = 0; k < 4; ++k) {
      auto t = [&](std::size_t c) {
        const json& v = expected["configurations"][c]["trials"][k]["time_to_coverage_s"][level];
        return v.is_number() ? v.get<double>() : 8.0;
      };
      d.push_back(t(0) - t(1));  // configurations: gmm first, then og
    }
    const double mean = (d[0] + d[1] + d[2] + d[3]) / 4.0;
    double ss = 0.0;
    for (double x : d) ss += (x - mean) * (x - mean);
    EXPECT_NEAR(pairs[level]["mean"].get<double>(), mean, 1e-9) << level;
    EXPECT_NEAR(pairs[level]["ci95"].get<double>(), 3.182 * std::sqrt(ss / 3.0) / 2.0, 1e-3) << level;
    EXPECT_EQ(pairs[level]["pairs"], 4);
    const auto faster = std::count_if(d.begin(), d.end(), [](double x) { return x < 0; });
    const auto ties = std::count_if(d.begin(), d.end(), [](double x) { return x == 0; });
    EXPECT_EQ(pairs[level]["gmm_faster"], faster);
    EXPECT_EQ(pairs[level]["ties"], ties);
    // Sign test by enumeration: every one of the 2^n sign patterns of the n untied pairs.
    const int n = static_cast<int>(4 - ties);
    int as_uneven = 0;
    for (int mask = 0; mask < (1 << n); ++mask) {
      const int f = __builtin_popcount(static_cast<unsigned>(mask));
      as_uneven += std::abs(2 * f - n) >= std::abs(2 * static_cast<int>(faster) - n) ? 1 : 0;
    }
    EXPECT_NEAR(pairs[level]["sign_test_p"].get<double>(), static_cast<double>(as_uneven) / (1 << n), 1e-12)
        << level;
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(m / "plots" / "coverage_gmm_0.25.png"));
  EXPECT_EQ(merged["merged_from"].size(), 2u);

  // A seed in two parts, or parts that differ in duration, are refused naming what and where.
  const auto twice = run_command(
      {bench(), "explore-merge", "--output", (dir.path() / "x").string(), a.string(), whole.string()}, 120);
  EXPECT_EQ(twice.exit_code, 2) << twice.output;
  EXPECT_NE(twice.output.find("seed 3 is in an earlier part"), std::string::npos) << twice.output;
  const auto shorter = dir.path() / "short";
  ASSERT_EQ(small_sweep(shorter, 1, 9, "4").exit_code, 0);
  const auto differ = run_command(
      {bench(), "explore-merge", "--output", (dir.path() / "y").string(), a.string(), shorter.string()}, 120);
  EXPECT_EQ(differ.exit_code, 2) << differ.output;
  EXPECT_NE(differ.output.find("duration_s is 4"), std::string::npos) << differ.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "y" / "summary.json"));
}

TEST(ExploreCli, WritesTimeToCoverageInTheIssuesShape) {
  ScratchDir dir;
  const auto r = small_sweep(dir.path(), 2, 3, "6", "0.25,unlimited");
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
