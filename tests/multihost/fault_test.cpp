/// @file fault_test.cpp
/// @brief Link faults on a robot's link (labels fault and multihost): a robot and the mothership in their
/// own network namespaces, discovery through the discovery server, the robot on a 0.25 Mbit/s tbf link.
/// - 10 % packet loss and 200 ms delay each way (speleo-link-forwarder, tests/multihost/loss-mission.yaml,
///   domain 121): every keyframe the robot published reaches the mothership, once.
/// - a 60 s outage (the robot's link down, outage-mission.yaml, domain 122): nothing reaches the mothership
///   while it lasts, the robot's writer keeps every keyframe (no write failure), and the queue drains after:
///   the mothership ends with every keyframe, once.
/// Oracles: the robot's own published count and the mothership's journal; the forwarder's and the
/// mothership's counters show the fault really happened.

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <map>
#include <set>
#include <thread>

#include "multihost_lab.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

const std::vector<std::uint32_t> kRobots = {1};

/// Every keyframe robot 1 published is journalled once, sequence numbers without a gap or repeat.
void expect_every_keyframe_once(const std::filesystem::path& out) {
  const nlohmann::json stats = read_json_file(out / "robots" / "1" / "stats.json");
  ASSERT_TRUE(stats.is_object());
  const auto published = stats["keyframes_published"].get<std::uint64_t>();
  EXPECT_EQ(stats["keyframe_write_failures"].get<std::uint64_t>(), 0u);
  const std::vector<JournalledKeyframe> journal = read_journal(out / "mothership");
  std::set<std::uint64_t> sequences;
  for (const JournalledKeyframe& j : journal) {
    EXPECT_EQ(j.robot_id, 1u);
    EXPECT_TRUE(sequences.insert(j.sequence).second) << "keyframe " << j.sequence << " journalled twice";
  }
  EXPECT_EQ(journal.size(), published);
  ASSERT_FALSE(sequences.empty());
  EXPECT_EQ(*sequences.rbegin() - *sequences.begin() + 1, sequences.size())
      << "a gap in the sequence numbers";
}

/// Polls until the mission is complete (robot done, mothership holding all), then stops it (SIGTERM).
void finish(ChildProcess& mission, const std::filesystem::path& out, std::chrono::seconds timeout) {
  MissionProgress progress;
  const bool complete = poll_until(
      [&] {
        progress = read_progress(out, kRobots);
        return progress.complete(kRobots) || mission.wait(std::chrono::milliseconds(0)).has_value();
      },
      timeout);
  mission.send(SIGTERM);
  const auto code = mission.wait(std::chrono::seconds(60));
  ASSERT_TRUE(complete) << progress.describe() << "\n" << mission.output();
  ASSERT_EQ(code, 0) << mission.output();
}

TEST(LinkFault, TenPercentLossAnd200msDelayLoseNoKeyframe) {
  if (const auto why = netns_unavailable()) GTEST_SKIP() << *why;
  ScratchDir dir;
  const NetnsLab lab("spl121", "10.77.121", {"robot1:11:250kbit:fwd", "mothership:20"});
  ChildProcess forwarder(
      lab.in("br", {forwarder_bin().string(), "--a", "v-robot1", "--b", "f-robot1", "--loss", "0.1",
                    "--delay-ms", "200", "--seed", "121", "--stats", (dir / "forwarder.json").string()}),
      dir / "forwarder.log");
  const std::filesystem::path out = dir / "mission";
  auto mission = start_mission(multihost_mission("loss-mission.yaml"), out);
  finish(*mission, out, std::chrono::seconds(180));
  forwarder.send(SIGTERM);
  ASSERT_EQ(forwarder.wait(std::chrono::seconds(10)), 0) << forwarder.output();
  expect_every_keyframe_once(out);

  // The fault was real: about 10 % of the IPv4 frames dropped each way (binomial, 5 sigma).
  const nlohmann::json fwd = read_json_file(dir / "forwarder.json");
  ASSERT_TRUE(fwd.is_object()) << forwarder.output();
  for (const auto& d : fwd["directions"]) {
    const double in = d["frames_in"].get<double>(), dropped = d["dropped"].get<double>();
    EXPECT_GT(in, 200.0) << d.dump();
    EXPECT_NEAR(dropped / in, 0.1, 5.0 * std::sqrt(0.09 / in) + 0.01) << d.dump();
  }
  std::cout << "loss: " << fwd.dump() << std::endl;
}

// A 60 s outage is longer than every discovery lease (3 s): the server drops the robot and tells the
// mothership, which drops the robot's writer, but nobody can tell the robot, which keeps its old proxy of the
// mothership's reader. When the link comes back and a heartbeat beats the mothership's initial ACKNACK
// (about 2 runs in 3 here), the mothership asks again for the keyframes it had before the outage and the
// robot's old proxy ignores it: the reader never delivers another sample (qos/stall_detector.hpp). The
// mothership's stall watch (dds.stall_timeout_s, 10 s by default) recreates its keyframe reader then; the
// test's oracle is only the outcome, every keyframe once, and it prints how often the watch acted.
TEST(LinkFault, SixtySecondOutageHoldsTheQueueAndDrainsAfter) {
  if (const auto why = netns_unavailable()) GTEST_SKIP() << *why;
  ScratchDir dir;
  const NetnsLab lab("spl122", "10.77.122", {"robot1:11:250kbit", "mothership:20"});
  const std::filesystem::path out = dir / "mission";
  auto mission = start_mission(multihost_mission("outage-mission.yaml"), out);
  // The outage starts once the mothership has fused a few keyframes (so discovery and matching are done).
  MissionProgress p;
  ASSERT_TRUE(poll_until(
      [&] {
        p = read_progress(out, kRobots);
        return p.fused.count(1) && p.fused.at(1) >= 3;
      },
      std::chrono::seconds(60)))
      << p.describe() << "\n"
      << mission->output();
  lab.link("robot1", false);
  const auto outage_end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  // Let the 3 s lease and the in-flight samples settle, then the mothership must hear nothing more.
  std::this_thread::sleep_for(std::chrono::seconds(5));  // part of the outage, not a wait for a result
  const MissionProgress at_start = read_progress(out, kRobots);
  std::this_thread::sleep_until(outage_end);  // the outage itself: 60 s with the link down
  const MissionProgress at_end = read_progress(out, kRobots);
  lab.link("robot1", true);
  EXPECT_EQ(at_end.fused.at(1), at_start.fused.at(1)) << "keyframes crossed a link that was down";
  EXPECT_GT(at_end.published.at(1), at_end.fused.at(1))
      << "the robot published nothing during the outage: " << at_end.describe();
  finish(*mission, out, std::chrono::seconds(120));
  expect_every_keyframe_once(out);
  const nlohmann::json summary = read_json_file(out / "mothership" / "summary.json");
  std::cout << "outage: at its start " << at_start.describe() << "at its end " << at_end.describe()
            << "; mothership service " << summary["service"].dump() << ", dds " << summary["dds"].dump()
            << std::endl;
}

}  // namespace
}  // namespace speleo::test
