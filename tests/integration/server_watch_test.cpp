/// @file server_watch_test.cpp
/// @brief A discovery client's view of its server (qos::ServerWatch) and the keyframe writer's renewal
/// after the server's return (KeyframePublisher::renew_writer), with a real fast-discovery-server process
/// on loopback (domain 196, port 17396) that the test kills and starts again.
///
/// Oracles: the watch's counts against what the test did to the server (killed once, started once); the
/// subscriber's own counts of distinct and duplicate keyframes against what was published, and of the writers
/// it matched (one more after the renewal).

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <thread>

#include "child_process.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/keyframe_publisher.hpp"
#include "speleo/robot_agent/keyframe_subscriber.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

constexpr const char* kServer = "/usr/bin/fast-discovery-server";
constexpr std::uint32_t kDomain = 196;

qos::ParticipantOptions client() {
  qos::ParticipantOptions o;
  o.domain_id = kDomain;
  o.transport.interface_whitelist = {"127.0.0.1"};
  o.discovery_server = qos::parse_discovery_server("127.0.0.1:17396");
  o.lease_duration_s = 2.0;
  o.lease_announcement_s = 0.5;
  return o;
}

TEST(ServerWatch, CountsTheServersLossAndReturnAndARenewedWriterServesTheReaderAgain) {
  if (access(kServer, X_OK) != 0) GTEST_SKIP() << kServer << " not found (Debian package fastdds-tools)";
  ScratchDir dir;
  const std::vector<std::string> server_argv = {kServer, "-i", "0", "-l", "127.0.0.1", "-p", "17396"};
  auto server = std::make_unique<ChildProcess>(server_argv, dir / "server.log");
  qos::Participant sender(client());
  qos::Participant receiver(client());
  ASSERT_NE(sender.server_watch(), nullptr);
  robot_agent::KeyframeSubscriber sub(receiver, {}, nullptr);
  robot_agent::KeyframePublisherOptions po;
  po.robot_id = 7;
  robot_agent::KeyframePublisher pub(sender, po);
  ASSERT_TRUE(pub.wait_for_readers(1, std::chrono::seconds(20)));
  std::vector<gmm::Gaussian> g(1);
  g[0].weight = 1.0f;
  const gmm::KeyframeGmm kf{gmm::GaussianMixture(g, 10), geometry::Pose{}};
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(pub.publish(kf));
  ASSERT_TRUE(sub.wait_for([](const auto& s) { return s.accepted >= 3; }, std::chrono::seconds(10)));
  EXPECT_EQ(sender.server_watch()->losses(), 0u);

  // The server goes away: the lease it announced (fast-discovery-server's default, 20 s) runs out at the
  // client.
  server->send(SIGKILL);
  (void)server->wait(std::chrono::seconds(5));
  ASSERT_TRUE(poll_until([&] { return sender.server_watch()->lost(); }, std::chrono::seconds(45)));
  EXPECT_EQ(sender.server_watch()->losses(), 1u);
  EXPECT_EQ(sender.server_watch()->returns(), 0u);
  server = std::make_unique<ChildProcess>(server_argv, dir / "server2.log");
  ASSERT_TRUE(poll_until([&] { return sender.server_watch()->returns() == 1; }, std::chrono::seconds(20)));
  EXPECT_FALSE(sender.server_watch()->lost());

  // A new writer (a new GUID) writes the history again: the reader gets each keyframe a second time and
  // drops it as a duplicate; nothing counts as newly published.
  const std::uint64_t writers_before = sub.stats().events.matched_total;  // writers the reader ever matched
  EXPECT_EQ(pub.renew_writer(), 3u);
  ASSERT_TRUE(sub.wait_for([](const auto& s) { return s.duplicates >= 3; }, std::chrono::seconds(20)))
      << "the renewed writer's history did not reach the reader";
  EXPECT_EQ(sub.stats().events.matched_total, writers_before + 1) << "the reader matched no new writer";
  ASSERT_TRUE(pub.publish(kf));
  ASSERT_TRUE(sub.wait_for([](const auto& s) { return s.accepted >= 4; }, std::chrono::seconds(10)));
  const auto ss = sub.stats();
  EXPECT_EQ(ss.accepted, 4u);
  EXPECT_EQ(ss.duplicates, 3u);
  EXPECT_EQ(ss.sequence_gaps, 0u);
  const auto ps = pub.stats();
  EXPECT_EQ(ps.keyframes_published, 4u);
  EXPECT_EQ(ps.rewritten, 3u);
  EXPECT_EQ(ps.writer_renewals, 1u);
}

}  // namespace
}  // namespace speleo::test
