/// @file trajectory_exchange_test.cpp
/// @brief Two robots' TrajectoryExchanges publishing as fast as they can at each other over real DDS (two
/// participants, UDP loopback, domain 198): neither may deadlock, and each must count what it published and
/// what it received from the other.
///
/// Why: a robot's exchange once held its own lock across the DDS write. The write delivers to the robot's
/// own reader of the topic (same participant) and takes that reader's lock, while a DDS thread delivering
/// the peer's trajectory holds the reader's lock and waits for the exchange's lock in the callback: a
/// lock-order inversion that froze an exploring robot's planner and main loop in 2 of 20 runs. Oracle: the
/// publishers finish within the deadline (a deadlocked one never does), and the counts equal what the other
/// side reports.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <functional>
#include <future>
#include <iostream>
#include <thread>

#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/team_clock.hpp"
#include "speleo/robot_agent/trajectory_exchange.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

constexpr std::uint32_t kDomain = 198;

qos::ParticipantOptions participant(const char* name) {
  qos::ParticipantOptions o;
  o.domain_id = kDomain;
  o.name = name;
  o.transport.interface_whitelist = {"127.0.0.1"};
  o.transport.initial_peers = {"127.0.0.1"};
  return o;
}

/// A short path whose x is @p x: the publish it came from can be told from what the peer holds.
std::vector<planning::FlatState> path_at(double x, double t0) {
  std::vector<planning::FlatState> out(20);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].time = t0 + 0.1 * static_cast<double>(i);
    out[i].position = Eigen::Vector3d(x, 0.01 * static_cast<double>(i), 1.0);
  }
  return out;
}

TEST(TrajectoryExchange, TwoRobotsPublishingFlatOutAtEachOtherNeitherDeadlocksAndBothCount) {
  qos::Participant pa(participant("exchange-1")), pb(participant("exchange-2"));
  const robot_agent::TeamClock clock{1.0};
  const auto hover = std::make_shared<const robot_agent::MotionTimeline>(planning::FlatState{});
  const geometry::Pose same;  // both map frames are the mission frame
  robot_agent::TrajectoryExchange a(pa, 1, {{2, {{1, 2}, same}}}, hover, clock);
  robot_agent::TrajectoryExchange b(pb, 2, {{1, {{0, 1}, same}}}, hover, clock);
  ASSERT_TRUE(poll_until(
      [&] {
        (void)a.publish(path_at(-1, clock.now()));
        (void)b.publish(path_at(-1, clock.now()));
        return a.stats().received > 0 && b.stats().received > 0;
      },
      std::chrono::seconds(20)));

  constexpr int kPublishes = 3000;
  std::atomic<bool> done{false};
  const auto flat_out = [&](robot_agent::TrajectoryExchange& x) {
    for (int i = 0; i < kPublishes; ++i) (void)x.publish(path_at(i, clock.now()));
  };
  auto fa = std::async(std::launch::async, flat_out, std::ref(a));
  auto fb = std::async(std::launch::async, flat_out, std::ref(b));
  auto reader = std::async(std::launch::async, [&] {  // as the robot's main loop and planner read them
    while (!done) {
      (void)a.stats();
      (void)b.peers();
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  if (fa.wait_until(deadline) != std::future_status::ready ||
      fb.wait_until(deadline) != std::future_status::ready) {
    std::cerr << "TrajectoryExchange: a publisher is still blocked after 30 s (deadlock)" << std::endl;
    std::_Exit(1);  // the deadlocked threads cannot be joined
  }
  done = true;
  reader.get();
  const auto sa = a.stats(), sb = b.stats();
  EXPECT_EQ(sa.write_failures + sb.write_failures, 0u);
  // Reliable, keep-last 1: the last trajectory each published is the one the other ends up holding.
  const auto holds_last = [](const robot_agent::TrajectoryExchange& x) {
    const std::vector<planning::PeerTrajectory> p = x.peers();
    return p.size() == 1 && !p[0].trajectory.empty() && p[0].trajectory[0].position.x() == kPublishes - 1;
  };
  EXPECT_TRUE(poll_until([&] { return holds_last(a) && holds_last(b); }, std::chrono::seconds(20)));
  EXPECT_GE(a.stats().published, static_cast<std::uint64_t>(kPublishes));
  EXPECT_GE(b.stats().published, static_cast<std::uint64_t>(kPublishes));
  EXPECT_LE(b.stats().received, a.stats().published);
  EXPECT_LE(a.stats().received, b.stats().published);
}

}  // namespace
}  // namespace speleo::test
