// Time to coverage and its confidence interval against closed forms.
#include "speleo/explore/time_to_coverage.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace speleo::explore {
namespace {

TEST(TimeToCoverage, InterpolatesBetweenTheSamplesAroundTheLevel) {
  const std::vector<CoverageSample> curve = {{0, 0.0}, {10, 0.2}, {20, 0.6}, {30, 0.6}, {40, 0.9}};
  EXPECT_DOUBLE_EQ(*time_to_reach(curve, 0.25), 10.0 + 10.0 * 0.05 / 0.4);
  EXPECT_DOUBLE_EQ(*time_to_reach(curve, 0.6), 20.0);
  EXPECT_DOUBLE_EQ(*time_to_reach(curve, 0.85), 30.0 + 10.0 * 0.25 / 0.3);
  EXPECT_FALSE(time_to_reach(curve, 0.95).has_value());
  EXPECT_DOUBLE_EQ(*time_to_reach(curve, 0.0), 0.0);
}

TEST(TimeToCoverage, StudentQuantilesMatchTheTableAndTheNormalLimit) {
  EXPECT_NEAR(t_quantile_975(1), 12.706, 1e-3);
  EXPECT_NEAR(t_quantile_975(39), 2.0227, 2e-3);  // the paper's 40 trials (published t table)
  EXPECT_NEAR(t_quantile_975(120), 1.9799, 1e-3);
  EXPECT_NEAR(t_quantile_975(100000), 1.95996, 1e-4);
  // The expansion used past 30 agrees with the table at 30.
  const double z = 1.959963984540054, n = 30.0;
  EXPECT_NEAR(z + (z * z * z + z) / (4 * n) + (5 * std::pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * n * n),
              t_quantile_975(30), 1e-3);
  for (std::size_t df = 1; df < 200; ++df) EXPECT_GE(t_quantile_975(df), t_quantile_975(df + 1)) << df;
  EXPECT_THROW((void)t_quantile_975(0), std::invalid_argument);
}

TEST(TimeToCoverage, SummaryOfTwoTrialsIsTheClosedForm) {
  // n = 2: s = |a - b| / sqrt(2), half-width = t_{0.975,1} s / sqrt(2) = 12.706 |a - b| / 2.
  const LevelSummary s = summarise({100.0, 140.0}, 700.0);
  EXPECT_DOUBLE_EQ(s.mean, 120.0);
  ASSERT_TRUE(s.ci95.has_value());
  EXPECT_NEAR(*s.ci95, 12.706 * 20.0, 1e-9);
  EXPECT_EQ(s.reached, 2u);
}

TEST(TimeToCoverage, UnreachedTrialsCountAtTheDuration) {
  const LevelSummary s = summarise({100.0, std::nullopt, 200.0}, 700.0);
  EXPECT_DOUBLE_EQ(s.mean, 1000.0 / 3.0);
  EXPECT_EQ(s.reached, 2u);
  EXPECT_EQ(s.trials, 3u);
  const double m = 1000.0 / 3.0;
  const double sd = std::sqrt(((100 - m) * (100 - m) + (700 - m) * (700 - m) + (200 - m) * (200 - m)) / 2.0);
  EXPECT_NEAR(*s.ci95, 4.303 * sd / std::sqrt(3.0), 1e-9);
  const LevelSummary one = summarise({50.0}, 700.0);
  EXPECT_FALSE(one.ci95.has_value());
  EXPECT_THROW((void)summarise({}, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::explore
