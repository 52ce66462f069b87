/// @file plan_lateness_test.cpp
/// @brief Planning rounds against their 1 Hz slots and the nearest-rank percentile
/// (robot_agent/plan_lateness.hpp), against brute force: every slot enumerated, every value tried.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "speleo/robot_agent/plan_lateness.hpp"

namespace speleo::robot_agent {
namespace {

TEST(PlanRound, MatchesTheSlotsEnumerated) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 5000; ++trial) {
    const double period = trial % 3 == 0 ? 1.0 : 0.2 + 1.8 * u(rng);
    const double start = 1.7e9 * (trial % 2) + 100.0 * u(rng);  // team clocks near unix time, and small ones
    const int oldest_k = static_cast<int>(10 * u(rng));
    const double oldest = start + oldest_k * period;
    const double ahead = oldest + 5.0 * period * u(rng);
    const double done = ahead + (u(rng) < 0.5 ? -0.3 : 2.0) * u(rng);  // before or after its plan's start
    // Brute force: the slots of the grid, the latest at or before ahead.
    int latest = oldest_k;
    for (int k = oldest_k; k < oldest_k + 100; ++k) {
      if (start + k * period <= ahead + 1e-9) latest = k;
    }
    const double slot = start + latest * period;
    const PlanRound r = plan_round(oldest, period, ahead, done);
    EXPECT_EQ(r.skipped, static_cast<std::uint64_t>(latest - oldest_k)) << trial;
    EXPECT_NEAR(r.slot, slot, 1e-6) << trial;
    EXPECT_NEAR(r.lateness_s, std::max(ahead, done) - slot, 1e-6) << trial;
    EXPECT_GE(r.lateness_s, 0.0);
  }
}

TEST(PlanRound, OnTimeRoundsAndOverruns) {
  // 1 Hz from t = 10, lead 0.3: begun at 9.75 for the state at 10.05 (a 0.1 s tick), ready at 9.9.
  PlanRound r = plan_round(10.0, 1.0, 10.05, 9.9);
  EXPECT_EQ(r.skipped, 0u);
  EXPECT_DOUBLE_EQ(r.slot, 10.0);
  EXPECT_NEAR(r.lateness_s, 0.05, 1e-12);
  // A plan that took 1.6 s: ready 1.3 s after its state's time, the next slot (11) got no round.
  r = plan_round(11.0, 1.0, 12.0, 13.3);
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_DOUBLE_EQ(r.slot, 12.0);
  EXPECT_NEAR(r.lateness_s, 1.3, 1e-12);
  EXPECT_THROW((void)plan_round(10.0, 0.0, 10.0, 10.0), std::invalid_argument);
  EXPECT_THROW((void)plan_round(10.0, 1.0, 9.0, 10.0), std::invalid_argument);
}

TEST(Percentile, IsTheNearestRank) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(u(rng) * 250);
    std::vector<double> v(n);
    for (double& x : v) x = std::floor(20.0 * u(rng)) / 4.0;  // ties included
    for (const double q : {0.01, 0.5, 0.9, 0.99, 1.0}) {
      // Brute force: the smallest value with at least q n values at or below it.
      double want = std::numeric_limits<double>::infinity();
      for (double c : v) {
        const auto at_or_below =
            static_cast<double>(std::count_if(v.begin(), v.end(), [&](double x) { return x <= c; }));
        if (at_or_below >= q * static_cast<double>(n) - 1e-9) want = std::min(want, c);
      }
      EXPECT_EQ(percentile(v, q), want) << "n " << n << " q " << q;
    }
  }
  EXPECT_EQ(percentile({}, 0.5), 0.0);
  EXPECT_EQ(percentile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_THROW((void)percentile({1.0}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::robot_agent
