/// @file stall_watch_test.cpp
/// @brief StallWatch: the StallDetector's verdicts named per peer, the wait restarted after each, and
/// recreations in a row backing off (timeout x 2, x 4, then x 4 again) until no peer is behind.

#include "speleo/qos/stall_watch.hpp"

#include <gtest/gtest.h>

#include <optional>

namespace speleo::qos {
namespace {

using std::chrono::milliseconds;
using Clock = StallWatch::Clock;

[[nodiscard]] qos::StallOptions options() {
  qos::StallOptions o;
  o.timeout = milliseconds(10'000);
  o.status_fresh = milliseconds(3'000);
  return o;
}

TEST(StallWatch, APeerBehindWithAFreshStatusAndNoSampleForTheTimeoutIsNamedOnce) {
  StallWatch watch(options());
  const Clock::time_point t0{};
  watch.on_samples(2, 5, t0);
  watch.on_samples(3, 4, t0);
  for (int s = 0; s <= 10; ++s) {  // statuses at 1 Hz: peer 2 says 9 published, peer 3 all it sent
    watch.on_status(2, 9, t0 + milliseconds(1000 * s));
    watch.on_status(3, 4, t0 + milliseconds(1000 * s));
  }
  EXPECT_FALSE(watch.take_stalled(t0 + milliseconds(9'999)));
  const auto why = watch.take_stalled(t0 + milliseconds(10'000));
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "peer 2 (reports 9 published, 5 held)");
  // Taken: the wait starts again (the reader was recreated), so it is not named again at once.
  EXPECT_FALSE(watch.take_stalled(t0 + milliseconds(10'500)));
}

TEST(StallWatch, APeerWhoseStatusIsStaleIsNotStalledItsLinkIsDown) {
  StallWatch watch(options());
  const Clock::time_point t0{};
  watch.on_samples(2, 5, t0);
  watch.on_status(2, 9, t0);
  EXPECT_FALSE(watch.take_stalled(t0 + milliseconds(20'000)));
  // The link back: fresh statuses at 1 Hz start the wait; a sample at 25 s starts it again.
  for (int s = 20; s <= 35; ++s) {
    watch.on_status(2, 12, t0 + milliseconds(1000 * s));
    if (s == 25) watch.on_samples(2, 8, t0 + milliseconds(25'000));
    if (s == 34) {
      EXPECT_FALSE(watch.take_stalled(t0 + milliseconds(34'999)));
    }
  }
  const auto why = watch.take_stalled(t0 + milliseconds(35'000));
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "peer 2 (reports 12 published, 8 held)");
}

/// The first instant in [from, to) (1 s statuses, 100 ms checks) at which the watch names a stalled peer.
[[nodiscard]] std::optional<int> first_stall_ms(StallWatch& watch, int from, int to, std::uint64_t held) {
  for (int ms = from; ms < to; ms += 100) {
    if (ms % 1000 == 0) watch.on_status(2, held + 5, Clock::time_point{} + milliseconds(ms));
    if (watch.take_stalled(Clock::time_point{} + milliseconds(ms))) return ms;
  }
  return std::nullopt;
}

TEST(StallWatch, RecreationsInARowWaitTwiceThenFourTimesTheTimeoutUntilThePeerCatchesUp) {
  StallWatch watch(options());
  watch.on_samples(2, 5, Clock::time_point{});
  EXPECT_EQ(first_stall_ms(watch, 0, 200'000, 5), 10'000);
  EXPECT_EQ(first_stall_ms(watch, 10'100, 200'000, 5), 30'000);   // + 2 x 10 s
  EXPECT_EQ(first_stall_ms(watch, 30'100, 200'000, 5), 70'000);   // + 4 x 10 s
  EXPECT_EQ(first_stall_ms(watch, 70'100, 200'000, 5), 110'000);  // capped at 4 x
  // Caught up (held = published), then behind again: one timeout after that.
  watch.on_samples(2, 10, Clock::time_point{} + milliseconds(110'500));
  watch.on_status(2, 10, Clock::time_point{} + milliseconds(111'000));
  EXPECT_FALSE(watch.take_stalled(Clock::time_point{} + milliseconds(111'000)));
  EXPECT_EQ(first_stall_ms(watch, 112'000, 200'000, 10), 122'000);
}

TEST(StallWatch, PeersAllHeldAreNeverStalled) {
  StallWatch watch(options());
  const Clock::time_point t0{};
  watch.on_samples(2, 9, t0);
  for (int s = 0; s <= 60; ++s) watch.on_status(2, 9, t0 + milliseconds(1000 * s));
  EXPECT_FALSE(watch.take_stalled(t0 + milliseconds(60'000)));
}

}  // namespace
}  // namespace speleo::qos
