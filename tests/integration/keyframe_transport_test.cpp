/// @file keyframe_transport_test.cpp
/// @brief Keyframes between real processes over UDP loopback and shared memory: every keyframe arrives
/// bit-exact, a late joiner receives the whole history, a killed publisher is noticed.

#include <signal.h>

#include <iostream>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "probe_runner.hpp"

namespace speleo::test {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr milliseconds kProcessTimeout{30000};

/// Exit code of @p child within the bound, printing its output when it is not 0.
int finish(ChildProcess& child, const char* what) {
  const std::optional<int> code = child.wait(kProcessTimeout);
  if (code != 0) std::cerr << what << " output:\n" << child.output() << '\n';
  return code.value_or(-1);
}

// ------------------------------------------------------------------------------------------------------------

class KeyframesArrive : public ::testing::TestWithParam<DdsCase> {};

TEST_P(KeyframesArrive, EveryKeyframeArrivesBitExactAndInOrder) {
  const DdsCase c = GetParam();
  const ScratchDir dir;
  constexpr int kCount = 200;
  ChildProcess sub(probe_args("receive-keyframes", c,
                              {"--expect", std::to_string(kCount), "--timeout-s", "25", "--dump",
                               (dir / "received.jsonl").string()}),
                   dir / "sub.log");
  // 100 Hz, K = 100, the compact form too: latency is measured at a realistic pace, not in a burst.
  ChildProcess pub(
      probe_args("publish-keyframes", c,
                 {"--count", std::to_string(kCount), "--components", "100", "--compact", "--rate-hz", "100",
                  "--wait-readers", "1", "--wait-s", "20", "--dump", (dir / "written.jsonl").string()}),
      dir / "pub.log");
  ASSERT_EQ(finish(pub, "publisher"), 0);
  ASSERT_EQ(finish(sub, "subscriber"), 0);

  const nlohmann::json report = parse_report(sub.last_line());
  ASSERT_TRUE(report.is_object()) << sub.output();
  EXPECT_EQ(report["received"], kCount);
  EXPECT_EQ(report["accepted"], kCount);
  EXPECT_EQ(report["rejected"], 0);
  EXPECT_EQ(report["sequence_gaps"], 0);
  // The oracle is the publisher's own record of what it handed to write().
  const std::vector<std::string> written = dump_lines(dir / "written.jsonl");
  const std::vector<std::string> received = dump_lines(dir / "received.jsonl");
  ASSERT_EQ(written.size(), static_cast<std::size_t>(kCount));
  EXPECT_EQ(received, written);
  const nlohmann::json& latency = report["latency_ms"];
  std::cout << c.transport << " keyframe latency (K=100, 100 Hz): p50 " << latency["p50"] << " ms, p99 "
            << latency["p99"] << " ms, max " << latency["max"] << " ms\n";
  RecordProperty("latency_p50_ms", latency["p50"].dump());
  RecordProperty("latency_p99_ms", latency["p99"].dump());
}

INSTANTIATE_TEST_SUITE_P(Transports, KeyframesArrive,
                         ::testing::Values(DdsCase{"udp", 40}, DdsCase{"shm", 41}),
                         [](const auto& info) { return case_name(info.param); });

// ------------------------------------------------------------------------------------------------------------

// More processes on one host than Fast DDS's default initial-peers range (4 participant ids per peer
// address): a mission with two robots, the mothership, the relay's four participants and the Earth station
// has 8, and in CI nobody met anybody. Five publishers (robots 1..5) and five receivers, ten participants
// on loopback UDP: every receiver must get every robot's keyframes, so participants whose ids are both 4 or
// more must find each other (transport.max_initial_peers_range).
TEST(ManyProcesses, TenParticipantsOnLoopbackUdpAllFindEachOther) {
  const DdsCase c{"udp", 157};
  const ScratchDir dir;
  constexpr int kRobots = 5, kCount = 3;
  std::vector<std::unique_ptr<ChildProcess>> children;
  for (int i = 0; i < kRobots; ++i) {
    const std::string n = std::to_string(i);
    children.push_back(std::make_unique<ChildProcess>(
        probe_args("receive-keyframes", c,
                   {"--expect", std::to_string(kRobots * kCount), "--timeout-s", "25"}),
        dir / ("sub" + n + ".log")));
    children.push_back(std::make_unique<ChildProcess>(
        probe_args("publish-keyframes", c,
                   {"--robot-id", std::to_string(i + 1), "--count", std::to_string(kCount), "--components",
                    "10", "--wait-readers", std::to_string(kRobots), "--wait-s", "25", "--hold-s", "40"}),
        dir / ("pub" + n + ".log")));
  }
  for (int i = 0; i < kRobots; ++i) {
    ChildProcess& sub = *children[2 * i];
    EXPECT_EQ(finish(sub, "subscriber"), 0) << "receiver " << i;
    const nlohmann::json report = parse_report(sub.last_line());
    ASSERT_TRUE(report.is_object()) << sub.output();
    EXPECT_EQ(report["received"], kRobots * kCount) << "receiver " << i;
  }
  for (int i = 0; i < kRobots; ++i) {
    children[2 * i + 1]->send(SIGTERM);
    EXPECT_EQ(finish(*children[2 * i + 1], "publisher"), 0) << "publisher " << i;
  }
}

// ------------------------------------------------------------------------------------------------------------

class LateJoiner : public ::testing::TestWithParam<DdsCase> {};

TEST_P(LateJoiner, SubscriberStartedAfterEverythingWasWrittenReceivesTheWholeHistory) {
  const DdsCase c = GetParam();
  const ScratchDir dir;
  constexpr int kCount = 300;
  ChildProcess pub(probe_args("publish-keyframes", c,
                              {"--count", std::to_string(kCount), "--components", "100", "--dump",
                               (dir / "written.jsonl").string(), "--ready-file", (dir / "ready").string(),
                               "--hold-s", "40"}),
                   dir / "pub.log");
  ASSERT_TRUE(wait_for_file(dir / "ready", kProcessTimeout)) << pub.output();

  ChildProcess sub(probe_args("receive-keyframes", c,
                              {"--expect", std::to_string(kCount), "--timeout-s", "20", "--dump",
                               (dir / "received.jsonl").string()}),
                   dir / "sub.log");
  ASSERT_EQ(finish(sub, "subscriber"), 0);
  pub.send(SIGTERM);
  EXPECT_EQ(finish(pub, "publisher"), 0);

  const nlohmann::json report = parse_report(sub.last_line());
  ASSERT_TRUE(report.is_object()) << sub.output();
  EXPECT_EQ(report["received"], kCount);
  EXPECT_EQ(report["sequence_gaps"], 0);
  EXPECT_EQ(dump_lines(dir / "received.jsonl"), dump_lines(dir / "written.jsonl"));
}

INSTANTIATE_TEST_SUITE_P(Transports, LateJoiner, ::testing::Values(DdsCase{"udp", 42}, DdsCase{"shm", 43}),
                         [](const auto& info) { return case_name(info.param); });

// ------------------------------------------------------------------------------------------------------------

class KilledPublisher : public ::testing::TestWithParam<DdsCase> {};

TEST_P(KilledPublisher, SubscriberNoticesAPublisherKilledWithoutGoodbye) {
  const DdsCase c = GetParam();
  const ScratchDir dir;
  ChildProcess sub(
      probe_args("receive-keyframes", c,
                 {"--expect", "20", "--timeout-s", "20", "--until-writer-lost", "--lost-timeout-s", "15"}),
      dir / "sub.log");
  ChildProcess pub(probe_args("publish-keyframes", c,
                              {"--count", "20", "--components", "50", "--wait-readers", "1", "--wait-s", "20",
                               "--ready-file", (dir / "ready").string(), "--hold-s", "60"}),
                   dir / "pub.log");
  // Ready = written and acknowledged by the subscriber.
  ASSERT_TRUE(wait_for_file(dir / "ready", kProcessTimeout)) << pub.output();
  const std::int64_t killed_at_ms = unix_ms();
  pub.send(SIGKILL);  // no goodbye: only the liveliness lease can tell
  EXPECT_EQ(pub.wait(kProcessTimeout), 128 + SIGKILL);
  ASSERT_EQ(finish(sub, "subscriber"), 0);

  const nlohmann::json report = parse_report(sub.last_line());
  ASSERT_TRUE(report.is_object()) << sub.output();
  EXPECT_EQ(report["received"], 20);
  EXPECT_EQ(report["writer_lost"], true);
  const std::int64_t noticed_after_ms = report["lost_noticed_at_ms"].get<std::int64_t>() - killed_at_ms;
  std::cout << c.transport << ": killed publisher noticed after " << noticed_after_ms << " ms via "
            << report["lost_via"] << '\n';
  // Keyframe writers' liveliness lease is 2 s, the participant lease 3 s.
  EXPECT_LT(noticed_after_ms, 6000);
}

INSTANTIATE_TEST_SUITE_P(Transports, KilledPublisher,
                         ::testing::Values(DdsCase{"udp", 44}, DdsCase{"shm", 45}),
                         [](const auto& info) { return case_name(info.param); });

}  // namespace
}  // namespace speleo::test
