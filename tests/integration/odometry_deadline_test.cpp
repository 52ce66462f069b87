/// @file odometry_deadline_test.cpp
/// @brief The odometry topic's 150 ms deadline: misses are counted on both sides when a writer goes silent.

#include <iostream>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "probe_runner.hpp"

namespace speleo::test {
namespace {

constexpr std::chrono::milliseconds kProcessTimeout{30000};

class OdometryDeadline : public ::testing::TestWithParam<DdsCase> {};

TEST_P(OdometryDeadline, MissesAreCountedWhenTheWriterGoesSilentAndNotBefore) {
  const DdsCase c = GetParam();
  const ScratchDir dir;
  ChildProcess watch(probe_args("watch-odometry", c, {"--expect-misses", "5", "--timeout-s", "20"}),
                     dir / "watch.log");
  // 20 Hz for 1 s (within the 150 ms deadline), then 1.5 s of silence: about 10 missed periods.
  ChildProcess pub(
      probe_args("publish-odometry", c,
                 {"--rate-hz", "20", "--active-s", "1", "--silent-s", "1.5", "--wait-readers", "1"}),
      dir / "pub.log");
  const std::optional<int> pub_code = pub.wait(kProcessTimeout);
  const std::optional<int> watch_code = watch.wait(kProcessTimeout);
  ASSERT_EQ(pub_code, 0) << pub.output();
  ASSERT_EQ(watch_code, 0) << watch.output();

  const nlohmann::json pub_report = parse_report(pub.last_line());
  const nlohmann::json watch_report = parse_report(watch.last_line());
  ASSERT_TRUE(pub_report.is_object()) << pub.output();
  ASSERT_TRUE(watch_report.is_object()) << watch.output();
  std::cout << c.transport << ": writer missed " << pub_report["offered_deadline_missed_active"]
            << " while active, " << pub_report["offered_deadline_missed_silent"] << " while silent; reader "
            << watch_report["requested_deadline_missed"] << " after " << watch_report["received"]
            << " samples\n";
  EXPECT_GE(pub_report["written"].get<int>(), 19);
  // Writing every 50 ms never misses a 150 ms deadline (one miss allowed for a stalled shared CPU).
  EXPECT_LE(pub_report["offered_deadline_missed_active"].get<int>(), 1);
  // 1.5 s of silence is 10 deadline periods of 150 ms; the callback fires once per period (the 10th races
  // the end of the silence).
  EXPECT_GE(pub_report["offered_deadline_missed_silent"].get<int>(), 8);
  EXPECT_LE(pub_report["offered_deadline_missed_silent"].get<int>(), 11);
  EXPECT_GE(watch_report["requested_deadline_missed"].get<int>(), 5);
  EXPECT_GE(watch_report["received"].get<int>(), 10);  // best effort on loopback: nearly all of ~20
}

INSTANTIATE_TEST_SUITE_P(Transports, OdometryDeadline,
                         ::testing::Values(DdsCase{"udp", 46}, DdsCase{"shm", 47}),
                         [](const auto& info) { return info.param.transport; });

}  // namespace
}  // namespace speleo::test
