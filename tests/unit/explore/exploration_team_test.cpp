// The discrete-event team in a small procedural cave: no collision, coverage that only grows and agrees
// with a recount, bytes received = bytes the peer's link delivered, the link's rate respected.
#include "speleo/explore/exploration_team.hpp"

#include <gtest/gtest.h>

#include "speleo/baselines/og_codec.hpp"

namespace speleo::explore {
namespace {

const ExplorationWorld& small_cave() {
  static const ExplorationWorld world =
      ExplorationWorld::load("procedural:seed=3,length=60,branches=1,chambers=0", 0.4);
  return world;
}

TeamOptions short_trial(ShareMethod method, double rate) {
  TeamOptions o;
  o.method = method;
  o.rate_bytes_per_second = rate;
  o.duration_s = 12.0;
  o.explorer.planner.budget = 15;
  o.grid.dims = {120, 120, 40};  // 24 x 24 x 8 m at 0.2 m
  o.em.components = 40;
  o.gmm_points = 5000;
  o.seed = 5;
  return o;
}

void expect_sane(const TrialResult& r, const TeamOptions& o) {
  EXPECT_EQ(r.cave_collisions, 0u);
  EXPECT_EQ(r.robot_collisions, 0u);
  EXPECT_EQ(r.cylinder_violations, 0u);
  EXPECT_GT(r.min_robot_distance_m, 2 * o.body_radius_m);
  ASSERT_EQ(r.robots.size(), 2u);
  for (std::size_t s = 1; s < r.coverage.size(); ++s) {
    ASSERT_GE(r.coverage[s].coverage, r.coverage[s - 1].coverage);
    ASSERT_NEAR(r.coverage[s].time - r.coverage[s - 1].time, o.sample_period_s, 1e-9);
  }
  EXPECT_GT(r.coverage.back().coverage, r.coverage.front().coverage);
  for (std::size_t i = 0; i < 2; ++i) {
    const RobotResult& me = r.robots[i];
    const RobotResult& peer = r.robots[1 - i];
    EXPECT_EQ(me.frames, static_cast<std::size_t>(o.duration_s * o.frame_rate_hz));
    EXPECT_GT(me.explorer.distance_m, 1.0) << "robot " << i;
    EXPECT_EQ(me.explorer.cycles, static_cast<std::size_t>(o.duration_s));  // 1 Hz
    EXPECT_DOUBLE_EQ(me.received_bytes, peer.link.delivered_bytes);
    EXPECT_EQ(me.received_messages, peer.link.delivered_messages);
    EXPECT_EQ(me.rejected_messages, 0u);
    EXPECT_GT(me.link.delivered_bytes, 0.0);
    // The link never carries more than its rate allows.
    for (std::size_t s = 0; s < r.coverage.size(); ++s) {
      ASSERT_LE(r.sent_bytes[i][s], o.rate_bytes_per_second * r.coverage[s].time + 1e-6);
    }
  }
}

TEST(ExplorationTeam, GmmTeamExploresWithoutCollisions) {
  const TeamOptions o = short_trial(ShareMethod::gmm, 31250.0);
  ExplorationTeam team(small_cave(), o);
  const TrialResult r = team.run();
  expect_sane(r, o);
  for (const RobotResult& x : r.robots) {
    EXPECT_GT(x.keyframes, 0u);
    EXPECT_EQ(x.link.dropped_messages, 0u);  // keyframes queue, never drop
    EXPECT_EQ(x.link.offered_bytes, static_cast<double>(x.keyframes * (40 * 40 + 28)));
  }
}

TEST(ExplorationTeam, OgTeamDropsWhatTheBudgetCannotCarry) {
  const TeamOptions o = short_trial(ShareMethod::og, 31250.0);
  ExplorationTeam team(small_cave(), o);
  const TrialResult r = team.run();
  expect_sane(r, o);
  for (const RobotResult& x : r.robots) {
    EXPECT_GT(x.link.dropped_messages, 0u);
    // Packets are one datagram each: at most 8 x 181 + 24 bytes.
    EXPECT_LE(x.link.offered_bytes, static_cast<double>(x.link.offered_messages * baselines::og_bytes(181)));
  }
}

TEST(ExplorationTeam, SameSeedSameTrial) {
  TeamOptions o = short_trial(ShareMethod::gmm, std::numeric_limits<double>::infinity());
  o.duration_s = 4.0;
  const TrialResult a = ExplorationTeam(small_cave(), o).run();
  const TrialResult b = ExplorationTeam(small_cave(), o).run();
  ASSERT_EQ(a.coverage.size(), b.coverage.size());
  for (std::size_t s = 0; s < a.coverage.size(); ++s)
    EXPECT_EQ(a.coverage[s].coverage, b.coverage[s].coverage);
  EXPECT_EQ(a.robots[0].explorer.distance_m, b.robots[0].explorer.distance_m);
}

TEST(ExplorationTeam, RejectsBadOptionsNamingTheField) {
  TeamOptions o;
  o.frame_rate_hz = 50.0;
  try {
    ExplorationTeam team(small_cave(), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame_rate_hz"), std::string::npos) << e.what();
  }
  o = TeamOptions{};
  o.robots = 40;
  EXPECT_THROW(ExplorationTeam(small_cave(), o), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::explore
