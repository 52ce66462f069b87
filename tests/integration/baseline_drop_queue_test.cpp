/// @file baseline_drop_queue_test.cpp
/// @brief OG change sets dropped beyond the link budget (`baseline: {queue_limit_s}`, issue 8 item 5: "OG
/// packets beyond the budget are dropped, as with TBF"), through real DDS: a robot's BaselinePublisher on
/// one participant with a flow controller, a BaselineSubscriber on another (UDP loopback, domain 197).
///
/// Oracle: a tbf's arithmetic done by hand. At 6,400 B per 100 ms (64,000 B/s, no MTU: nothing reserved)
/// a 0.1 s queue holds 6,400 B; one frame's change set offered at once as 1,472-byte packets (181 cells,
/// 8 n + 24 B) fits 4 of them (5,888 B), the 5th does not (7,360 B), and every later full packet neither;
/// a last short packet of 10 cells (104 B) does (5,992 B). So exactly cells [0, 724) and the last 10 reach
/// the peer, and the publisher counts the rest as dropped.

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <vector>

#include "speleo/baselines/og_codec.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/baseline_publisher.hpp"
#include "speleo/robot_agent/baseline_subscriber.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using occupancy::KeyedLogOdds;
using occupancy::VoxelKey;

constexpr std::uint32_t kDomain = 197;

qos::ParticipantOptions participant(const char* name, bool budget) {
  qos::ParticipantOptions o;
  o.domain_id = kDomain;
  o.name = name;
  o.transport.interface_whitelist = {"127.0.0.1"};
  o.transport.initial_peers = {"127.0.0.1"};
  if (budget) {
    qos::LinkBudget b;
    b.bytes_per_period = 6400;
    b.period_ms = 100;
    o.link_budget = b;
  }
  return o;
}

/// @p n voxels along x from (0, 0, 0): distinct and in key_less order.
std::vector<KeyedLogOdds> row_of(std::size_t n) {
  std::vector<KeyedLogOdds> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back({VoxelKey(static_cast<int>(i), 0, 0), 0.5f + 0.001f * i});
  return out;
}

TEST(BaselineDropQueue, AFramesPacketsBeyondTheQueueAreDroppedAsATbfDropsThem) {
  qos::Participant sender(participant("drop-queue-sender", true));
  qos::Participant receiver(participant("drop-queue-receiver", false));
  std::mutex m;
  std::vector<KeyedLogOdds> got;
  robot_agent::BaselineSubscriberOptions so;
  so.resolution = 0.2;
  robot_agent::BaselineSubscriber sub(receiver, so, [&](std::uint32_t, auto voxels, bool) {
    const std::lock_guard lock(m);
    got.insert(got.end(), voxels.begin(), voxels.end());
  });
  robot_agent::BaselinePublisherOptions po;
  po.robot_id = 4;
  po.resolution = 0.2;
  po.use_link_budget = true;
  po.queue_limit_s = 0.1;
  robot_agent::BaselinePublisher pub(sender, po);

  const std::size_t full = 20, tail = 10, per = baselines::kOgPacketCells;
  const std::vector<KeyedLogOdds> in = row_of(full * per + tail);
  pub.publish(in);

  std::vector<KeyedLogOdds> want(in.begin(), in.begin() + 4 * per);
  want.insert(want.end(), in.end() - tail, in.end());
  (void)poll_until(
      [&] {
        const std::lock_guard lock(m);
        return got.size() >= want.size();
      },
      std::chrono::seconds(20));
  (void)poll_until([&] { return pub.idle(); }, std::chrono::seconds(20));  // everything written acknowledged
  ASSERT_TRUE(pub.idle());
  {
    const std::lock_guard lock(m);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(got[i].key, want[i].key) << i;
      EXPECT_EQ(got[i].log_odds, want[i].log_odds) << i;
    }
  }
  const robot_agent::BaselinePublisherStats s = pub.stats();
  EXPECT_EQ(s.packets_offered, full + 1);
  EXPECT_EQ(s.packets_dropped, full - 4);
  EXPECT_EQ(s.voxels_dropped, (full - 4) * per);
  EXPECT_EQ(s.bytes_offered, full * baselines::og_bytes(per) + baselines::og_bytes(tail));
  EXPECT_EQ(s.bytes_dropped, (full - 4) * baselines::og_bytes(per));
  EXPECT_EQ(s.voxels_published, want.size());
  EXPECT_EQ(s.bytes_published, baselines::og_bytes(want.size()));  // one chunk of 734 cells
}

TEST(BaselineDropQueue, RefusedWithoutABudgetOrForOctomap) {
  qos::Participant plain(participant("drop-queue-plain", false));
  robot_agent::BaselinePublisherOptions po;
  po.queue_limit_s = 0.5;
  po.use_link_budget = false;
  EXPECT_THROW(robot_agent::BaselinePublisher(plain, po), std::invalid_argument);
  qos::Participant budgeted(participant("drop-queue-om", true));
  po.use_link_budget = true;
  po.method = baselines::MapMethod::kOm;
  EXPECT_THROW(robot_agent::BaselinePublisher(budgeted, po), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::test
