/// @file trajectory_wire_test.cpp
/// @brief A committed motion to its wire form and back (robot_agent/trajectory_wire.hpp): the receiver's
/// timed positions are the sender's states moved by T_ij (computed here with Eigen from the pose's own
/// parameters), at the same team times within the wire's float and nanosecond precision, for time scales 1
/// and 0.5; malformed trajectories are refused.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "speleo/planning/motion_primitive.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/trajectory_wire.hpp"

namespace speleo::robot_agent {
namespace {

using planning::FlatState;

/// A committed motion as the explorer loop shares it: sampled every 0.1 s from @p from to its rest.
[[nodiscard]] std::vector<FlatState> flight(double from) {
  FlatState start;
  start.position = {12.0, -7.5, 1.2};
  start.yaw = 2.0;
  start.time = from;
  const planning::MotionLimits limits;
  const planning::PrimitiveTiming timing;
  const auto p =
      planning::MotionPrimitive::make(start, planning::Action{{2.0, 0.0, -0.25}, 0.5}, limits, timing);
  MotionTimeline timeline(start);
  timeline.commit(p, planning::MotionPrimitive::stopping(p.end(), limits, timing));
  return sample_committed(timeline, from, 0.1, speleo::MAX_TRAJECTORY_WAYPOINTS);
}

/// T_ij applied by hand: R = Rz(yaw) Ry(pitch) Rx(roll), then the translation.
[[nodiscard]] Eigen::Vector3d moved(const Eigen::Vector3d& p, const Eigen::Vector3d& t, double roll,
                                    double pitch, double yaw) {
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return r * p + t;
}

TEST(TrajectoryWire, RoundTripMovesIntoTheReceiversFrameAtTheSameTeamTimes) {
  const Eigen::Vector3d t_ij(-4.0, 3.0, 0.5);
  const double roll = 0.0, pitch = 0.0, yaw = 0.23;  // start transforms: yaw only, as in the missions
  const geometry::Pose to_own = geometry::Pose::from_xyz_rpy(t_ij.x(), t_ij.y(), t_ij.z(), roll, pitch, yaw);
  for (const double scale : {1.0, 0.5}) {
    const TeamClock clock{scale};
    const double now = clock.now();  // team times of today's unix clock (~1.8e9 s x scale)
    const std::vector<FlatState> states = flight(now);
    ASSERT_GT(states.size(), 30u);  // 2 s primitive + 1.5 s stop at 0.1 s, plus the rest state

    const speleo::PlannedTrajectory msg = trajectory_to_wire(states, 7, 41, clock);
    EXPECT_EQ(msg.robot_id(), 7u);
    EXPECT_EQ(msg.sequence_number(), 41u);
    EXPECT_EQ(msg.stamp_ns(), clock.to_unix_ns(states.front().time));
    ASSERT_EQ(msg.waypoints().size(), states.size());
    // Wire times are wall seconds: team seconds / scale.
    const double last_wall = (states.back().time - states.front().time) / scale;
    EXPECT_NEAR(msg.waypoints().back().time_from_start_s(), last_wall, 1e-5);

    const auto got = trajectory_from_wire(msg, to_own, clock);
    ASSERT_TRUE(got.has_value());
    ASSERT_EQ(got->size(), states.size());
    for (std::size_t k = 0; k < states.size(); ++k) {
      // Team time: stamp_ns (1 ns, and a double of ~1.8e18 ns: 256 ns) plus a float of a few seconds.
      EXPECT_NEAR((*got)[k].time, states[k].time, 2e-6) << "waypoint " << k << ", scale " << scale;
      // Position: float poses (a few micrometres at 15 m).
      const Eigen::Vector3d want = moved(states[k].position, t_ij, roll, pitch, yaw);
      EXPECT_LT(((*got)[k].position - want).norm(), 2e-5) << "waypoint " << k;
      if (k > 0) {
        EXPECT_GE((*got)[k].time, (*got)[k - 1].time);
      }
    }
  }
}

TEST(TrajectoryWire, TiltedTransformAndIdentity) {
  const TeamClock clock{1.0};
  const std::vector<FlatState> states = flight(1.7e9);
  const speleo::PlannedTrajectory msg = trajectory_to_wire(states, 2, 0, clock);
  const auto same = trajectory_from_wire(msg, geometry::Pose(), clock);
  ASSERT_TRUE(same.has_value());
  const auto tilted = trajectory_from_wire(msg, geometry::Pose::from_xyz_rpy(1, 2, 3, 0.1, -0.2, 3.0), clock);
  ASSERT_TRUE(tilted.has_value());
  for (std::size_t k = 0; k < states.size(); ++k) {
    EXPECT_LT(((*same)[k].position - states[k].position).norm(), 2e-5);
    EXPECT_LT(((*tilted)[k].position - moved(states[k].position, {1, 2, 3}, 0.1, -0.2, 3.0)).norm(), 2e-5);
  }
}

TEST(TrajectoryWire, MalformedTrajectoriesAreRefused) {
  const TeamClock clock{1.0};
  const speleo::PlannedTrajectory good = trajectory_to_wire(flight(1.7e9), 2, 0, clock);
  ASSERT_TRUE(trajectory_from_wire(good, geometry::Pose(), clock).has_value());

  speleo::PlannedTrajectory empty = good;
  empty.waypoints().clear();
  EXPECT_FALSE(trajectory_from_wire(empty, geometry::Pose(), clock).has_value());

  speleo::PlannedTrajectory nan_pose = good;
  nan_pose.waypoints()[3].pose()[1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(trajectory_from_wire(nan_pose, geometry::Pose(), clock).has_value());

  speleo::PlannedTrajectory inf_time = good;
  inf_time.waypoints()[2].time_from_start_s(std::numeric_limits<float>::infinity());
  EXPECT_FALSE(trajectory_from_wire(inf_time, geometry::Pose(), clock).has_value());

  speleo::PlannedTrajectory backwards = good;
  backwards.waypoints()[5].time_from_start_s(backwards.waypoints()[4].time_from_start_s() - 0.01f);
  EXPECT_FALSE(trajectory_from_wire(backwards, geometry::Pose(), clock).has_value());

  EXPECT_THROW((void)trajectory_to_wire({}, 2, 0, clock), std::invalid_argument);
  const std::vector<FlatState> too_many(speleo::MAX_TRAJECTORY_WAYPOINTS + 1);
  EXPECT_THROW((void)trajectory_to_wire(too_many, 2, 0, clock), std::invalid_argument);
  EXPECT_NO_THROW(
      (void)trajectory_to_wire(std::vector<FlatState>(speleo::MAX_TRAJECTORY_WAYPOINTS), 2, 0, clock));
}

}  // namespace
}  // namespace speleo::robot_agent
