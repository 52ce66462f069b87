/// @file stall_detector_test.cpp
/// @brief StallDetector on scripted timelines whose answer is known by construction: a reader stuck while
/// its writer reports more is stalled exactly one timeout after the wait started, never before; a slow
/// backlog, a link that is down, a source ahead of its own status and a reset never are.

#include <gtest/gtest.h>

#include <stdexcept>

#include "speleo/qos/stall_detector.hpp"

namespace speleo::qos {
namespace {

using Clock = StallDetector::Clock;
using std::chrono::milliseconds;
using Ids = std::vector<std::uint32_t>;

const Clock::time_point t0 = Clock::time_point{} + std::chrono::hours(1);

[[nodiscard]] Clock::time_point at(int ms) {
  return t0 + milliseconds(ms);
}

[[nodiscard]] StallDetector detector() {
  return StallDetector(StallOptions{milliseconds(10'000), milliseconds(3'000)});
}

TEST(StallDetector, RefusesNonPositiveTimes) {
  EXPECT_THROW(StallDetector(StallOptions{milliseconds(0), milliseconds(1)}), std::invalid_argument);
  EXPECT_THROW(StallDetector(StallOptions{milliseconds(1), milliseconds(0)}), std::invalid_argument);
}

TEST(StallDetector, CaughtUpSourceIsNeverStalled) {
  StallDetector d = detector();
  d.on_samples(1, 5, at(0));
  for (int s = 0; s <= 60; ++s) {
    d.on_status(1, 5, at(s * 1000));
    EXPECT_EQ(d.stalled(at(s * 1000)), Ids{}) << s;
  }
}

TEST(StallDetector, StuckReaderIsStalledOneTimeoutAfterFallingBehind) {
  StallDetector d = detector();
  d.on_samples(1, 4, at(0));
  d.on_status(1, 4, at(500));
  d.on_status(1, 5, at(1'500));  // falls behind here: the wait starts
  for (int ms = 2'500; ms < 11'500; ms += 1'000) {
    d.on_status(1, 5, at(ms));
    EXPECT_EQ(d.stalled(at(ms)), Ids{}) << ms;
  }
  d.on_status(1, 6, at(11'499));  // more published while behind: does not restart the wait
  EXPECT_EQ(d.stalled(at(11'499)), Ids{});
  EXPECT_EQ(d.stalled(at(11'500)), Ids{1});
}

TEST(StallDetector, SlowBacklogThatKeepsDeliveringIsNotStalled) {
  StallDetector d = detector();
  // 40 published at once, one arriving every 9 s (just inside the timeout): behind for 6 minutes.
  d.on_samples(1, 0, at(0));
  for (int k = 1; k <= 40; ++k) {
    for (int s = 0; s < 9; ++s) {
      const int now = (k - 1) * 9'000 + s * 1'000;
      d.on_status(1, 40, at(now));
      EXPECT_EQ(d.stalled(at(now + 999)), Ids{}) << k << " " << s;
    }
    d.on_samples(1, static_cast<std::uint64_t>(k), at(k * 9'000));
  }
}

TEST(StallDetector, LinkDownIsNotAStallAndTheWaitRestartsWhenItComesBack) {
  StallDetector d = detector();
  d.on_samples(1, 4, at(0));
  d.on_status(1, 9, at(1'000));  // behind; then the link goes down: no status, no sample for 60 s
  EXPECT_EQ(d.stalled(at(11'000)), Ids{}) << "status 10 s old says nothing about the link";
  EXPECT_EQ(d.stalled(at(61'000)), Ids{});
  // The link is back (statuses every second again): the backlog gets a whole timeout to start.
  for (int ms = 62'000; ms <= 71'000; ms += 1'000) {
    d.on_status(1, 36, at(ms));
    EXPECT_EQ(d.stalled(at(ms)), Ids{}) << ms;
  }
  EXPECT_EQ(d.stalled(at(71'999)), Ids{});
  EXPECT_EQ(d.stalled(at(72'000)), Ids{1});
}

TEST(StallDetector, SourceAheadOfItsStatusOrWithoutStatusIsNeverStalled) {
  StallDetector d = detector();
  d.on_samples(1, 30, at(0));
  d.on_status(1, 2, at(0));   // a restarted robot counting from 0 again
  d.on_samples(2, 3, at(0));  // no status from robot 2 at all
  EXPECT_EQ(d.stalled(at(2'000)), Ids{});
  d.on_status(1, 2, at(20'000));
  EXPECT_EQ(d.stalled(at(20'000)), Ids{});
}

/// Statuses of every source in @p ids, one a second over [from, to].
void statuses(StallDetector& d, const Ids& ids, std::uint64_t published, int from, int to) {
  for (int ms = from; ms <= to; ms += 1'000) {
    for (std::uint32_t id : ids) d.on_status(id, published, at(ms));
  }
}

TEST(StallDetector, ResetRestartsEveryWaitAndSourcesAreReportedInOrder) {
  StallDetector d = detector();
  for (std::uint32_t id : {7u, 3u, 5u}) d.on_samples(id, 1, at(0));
  statuses(d, {7, 3, 5}, 2, 0, 8'000);
  statuses(d, {5}, 1, 9'000, 9'000);  // 5 caught up (its status says 1)
  statuses(d, {3, 7}, 2, 9'000, 9'000);
  EXPECT_EQ(d.stalled(at(9'999)), Ids{});
  EXPECT_EQ(d.stalled(at(10'000)), (Ids{3, 7}));
  d.reset(at(10'000));
  statuses(d, {3, 7}, 2, 11'000, 19'000);
  EXPECT_EQ(d.stalled(at(19'999)), Ids{});
  EXPECT_EQ(d.stalled(at(20'000)), (Ids{3, 7}));
  d.on_samples(3, 2, at(20'000));  // 3 delivered: caught up
  EXPECT_EQ(d.stalled(at(20'000)), Ids{7});
  EXPECT_EQ(d.sources().at(3).held, 2u);
  EXPECT_EQ(d.sources().at(7).published, 2u);
}

}  // namespace
}  // namespace speleo::qos
