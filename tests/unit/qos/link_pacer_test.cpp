/// @file link_pacer_test.cpp
/// @brief LinkPacer against brute force: every window of the configured length holds at most the budget,
/// a saturating backlog fills what sample granularity allows, an idle link gets no saved-up burst, and the
/// wire cost model counts its datagrams.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "speleo/qos/link_pacer.hpp"

namespace speleo::qos {
namespace {

using Clock = LinkPacer::Clock;
using std::chrono::milliseconds;

struct Booked {
  Clock::time_point at;
  std::uint64_t cost;
};

/// Brute force: the most bytes booked in any half-open window [t, t + window) that starts at a release.
[[nodiscard]] std::uint64_t max_in_any_window(const std::vector<Booked>& b, Clock::duration window) {
  std::uint64_t best = 0;
  for (const Booked& start : b) {
    std::uint64_t sum = 0;
    for (const Booked& x : b)
      if (x.at >= start.at && x.at < start.at + window) sum += x.cost;
    best = std::max(best, sum);
  }
  return best;
}

TEST(LinkPacer, NoWindowAboveBudgetUnderRandomSaturatingLoad) {
  LinkPacerOptions o;
  o.bytes_per_second = 31250.0;
  o.window = milliseconds(1000);
  o.jitter_margin = milliseconds(0);
  LinkPacer pacer(o);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint64_t> size(200, 9000);
  const Clock::time_point t0 = Clock::now();
  std::vector<Booked> booked;
  Clock::time_point now = t0;
  for (int i = 0; i < 400; ++i) {
    const std::uint64_t c = size(rng);
    const Clock::time_point at = pacer.reserve(c, now);
    ASSERT_GE(at, now);
    if (!booked.empty()) {
      ASSERT_GE(at, booked.back().at);  // FIFO: releases never reorder
    }
    booked.push_back({at, c});
    now = at;  // a saturating publisher writes the next one as soon as it is let go
  }
  EXPECT_LE(max_in_any_window(booked, o.window), 31250u);
  // Sample-granular bound: over the run, the mean rate is at least budget - one largest sample per window.
  const double span_s = std::chrono::duration<double>(booked.back().at - booked.front().at).count();
  std::uint64_t total = 0;
  for (std::size_t i = 0; i + 1 < booked.size(); ++i) total += booked[i].cost;
  EXPECT_GE(static_cast<double>(total) / span_s, 31250.0 - 9000.0);
}

TEST(LinkPacer, EqualSamplesFillFloorOfBudgetPerWindowAndSpreadOnTheGrid) {
  LinkPacerOptions o;
  o.bytes_per_second = 31250.0;
  o.jitter_margin = milliseconds(10);
  LinkPacer pacer(o);
  const std::uint64_t c = 4300;  // floor(31250 / 4300) = 7 per window
  const Clock::time_point t0 = Clock::now();
  std::vector<Booked> booked;
  for (int i = 0; i < 70; ++i) booked.push_back({pacer.reserve(c, t0), c});
  EXPECT_LE(max_in_any_window(booked, milliseconds(1010)), 7u * c);
  // Every window of 1 s + margin holds exactly 7 once the backlog runs: the bound is reached, not undershot.
  EXPECT_EQ(max_in_any_window(booked, milliseconds(1010)), 7u * c);
  // Grid: consecutive releases at least c / rate apart (no burst at a window's start).
  const auto slot = std::chrono::duration<double>(static_cast<double>(c) / 31250.0);
  for (std::size_t i = 1; i < booked.size(); ++i)
    EXPECT_GE(std::chrono::duration<double>(booked[i].at - booked[i - 1].at).count(), slot.count() - 1e-6);
  // 70 samples = 10 windows of 7: the 70th starts the tenth window, 9 spans after the first.
  EXPECT_NEAR(std::chrono::duration<double>(booked.back().at - t0).count(), 9 * 1.010 + 6 * slot.count(),
              1e-3);
}

TEST(LinkPacer, IdleLinkSavesNoBurst) {
  LinkPacerOptions o;
  o.bytes_per_second = 10000.0;
  LinkPacer pacer(o);
  const Clock::time_point t0 = Clock::now();
  EXPECT_EQ(pacer.reserve(1000, t0), t0);
  const Clock::time_point later = t0 + std::chrono::seconds(5);
  EXPECT_EQ(pacer.reserve(1000, later), later);
  const Clock::time_point second = pacer.reserve(1000, later);
  EXPECT_NEAR(std::chrono::duration<double>(second - later).count(), 0.1, 1e-6);  // on the grid, not at once
}

TEST(LinkPacer, OversizeSampleGetsAWindowOfItsOwn) {
  LinkPacerOptions o;
  o.bytes_per_second = 1000.0;
  o.jitter_margin = milliseconds(0);
  LinkPacer pacer(o);
  const Clock::time_point t0 = Clock::now();
  (void)pacer.reserve(500, t0);
  const Clock::time_point big = pacer.reserve(5000, t0);
  EXPECT_EQ(big, t0 + std::chrono::seconds(1));  // after the trailing window emptied
  EXPECT_EQ(pacer.oversize(), 1u);
  EXPECT_EQ(pacer.bytes_released(), 5500u);
}

TEST(LinkPacer, RejectsBadOptions) {
  LinkPacerOptions o;
  o.bytes_per_second = 0.0;
  EXPECT_THROW(LinkPacer{o}, std::invalid_argument);
  o = {};
  o.grid_fraction = 1.5;
  EXPECT_THROW(LinkPacer{o}, std::invalid_argument);
}

TEST(WireCost, CountsHeadersPerDatagram) {
  WireCost w;
  EXPECT_EQ(w.of(4064), 4064u + 112u + 128u);  // one datagram
  w.fragment_payload_bytes = 1360;
  EXPECT_EQ(w.of(4064), 4064u + 3u * 112u + 128u);  // ceil(4064 / 1360) = 3 fragments
  EXPECT_EQ(w.of(1360), 1360u + 112u + 128u);
}

}  // namespace
}  // namespace speleo::qos
