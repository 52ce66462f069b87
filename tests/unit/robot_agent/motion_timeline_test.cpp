/// @file motion_timeline_test.cpp
/// @brief MotionTimeline and sample_committed (robot_agent/motion_timeline.hpp) against the closed form of a
/// straight primitive from rest and its stop (smoothstep ramps: the velocity is a cubic in time, so the
/// primitives' Simpson integration is exact and so is the closed form), and against a brute-force
/// integration of the reported velocities for a turning one.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "speleo/planning/motion_primitive.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"

namespace speleo::robot_agent {
namespace {

using planning::Action;
using planning::FlatState;
using planning::MotionLimits;
using planning::MotionPrimitive;
using planning::PrimitiveTiming;

/// Integral from 0 of the smoothstep ramp r(x) = 3x^2 - 2x^3 (x in [0, 1]), continued at slope 1.
double ramp_integral(double x) {
  return x >= 1.0 ? 0.5 + (x - 1.0) : x * x * x - 0.5 * x * x * x * x;
}

/// A straight flight from rest: body velocity @p u at yaw @p yaw from @p t0, for the 2 s primitive, then
/// its stop. The closed form of where it is at any time.
struct StraightFlight {
  MotionLimits limits;
  PrimitiveTiming timing;
  Eigen::Vector3d p0{3.0, -2.0, 1.0};
  double yaw = 0.3;
  double t0 = 1000.0;
  // Body m/s, climbing at full vertical speed; |u| = 2 m/s exactly, so the ramps last 1.5 s = 15 samples and
  // end on a sample (Simpson's rule is exact on each side of a ramp's end, not across it).
  Eigen::Vector3d u{std::sqrt(4.0 - 0.0625), 0.0, 0.25};

  [[nodiscard]] Eigen::Vector3d world_u() const {
    return Eigen::Vector3d(std::cos(yaw) * u.x() - std::sin(yaw) * u.y(),
                           std::sin(yaw) * u.x() + std::cos(yaw) * u.y(), u.z());
  }
  /// Ramp time of a change of body velocity by |u| (the library's rule: 1.5 |dv| / a_max, at least min_ramp).
  [[nodiscard]] double ramp() const {
    return std::max(timing.min_ramp, 1.5 * u.norm() / limits.max_acceleration);
  }
  [[nodiscard]] double stop_start() const { return t0 + timing.duration; }
  [[nodiscard]] double rest_time() const { return stop_start() + ramp(); }

  [[nodiscard]] FlatState start_state() const {
    FlatState s;
    s.position = p0;
    s.yaw = yaw;
    s.time = t0;
    return s;
  }
  /// Position at team time @p t (hover at p0 before t0).
  [[nodiscard]] Eigen::Vector3d position(double t) const {
    const double r = ramp();
    if (t <= t0) return p0;
    if (t <= stop_start()) return p0 + world_u() * (r * ramp_integral((t - t0) / r));
    const Eigen::Vector3d p1 = p0 + world_u() * (r * ramp_integral(timing.duration / r));
    const double s = std::min(t, rest_time()) - stop_start();
    return p1 + world_u() * (s - r * ramp_integral(s / r));
  }
  [[nodiscard]] MotionPrimitive primitive() const {
    return MotionPrimitive::make(start_state(), Action{u, 0.0}, limits, timing);
  }
};

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol, const std::string& what) {
  EXPECT_LT((a - b).norm(), tol) << what << ": " << a.transpose() << " vs " << b.transpose();
}

TEST(MotionTimeline, HoversAtItsStartAtEveryTime) {
  FlatState start;
  start.position = {1.0, 2.0, 3.0};
  start.velocity = {0.5, 0.0, 0.0};  // a start velocity is dropped: the robot hovers
  start.yaw = -1.0;
  start.yaw_rate = 0.2;
  start.time = 55.0;
  const MotionTimeline timeline(start);
  EXPECT_EQ(timeline.rest_time(), -std::numeric_limits<double>::infinity());
  for (double t : {-1e6, 0.0, 55.0, 1e9}) {
    const FlatState s = timeline.state_at(t);
    EXPECT_EQ(s.position, start.position);
    EXPECT_EQ(s.velocity, Eigen::Vector3d::Zero());
    EXPECT_EQ(s.yaw, -1.0);
    EXPECT_EQ(s.yaw_rate, 0.0);
    EXPECT_EQ(s.time, t);
  }
}

TEST(MotionTimeline, StraightPrimitiveStopAndHoverMatchTheClosedForm) {
  const StraightFlight f;
  const MotionPrimitive p = f.primitive();
  const MotionPrimitive q = MotionPrimitive::stopping(p.end(), f.limits, f.timing);
  MotionTimeline timeline(f.start_state());
  timeline.commit(p, q);
  EXPECT_NEAR(timeline.rest_time(), f.rest_time(), 1e-12);
  for (double t = f.t0 - 1.0; t <= f.rest_time() + 2.0; t += 0.0137) {
    const FlatState s = timeline.state_at(t);
    expect_near(s.position, f.position(t), 1e-9, "t - t0 = " + std::to_string(t - f.t0));
    EXPECT_EQ(s.time, t);
    EXPECT_NEAR(s.yaw, f.yaw, 1e-12);
  }
  // At rest (and after): no velocity, exactly where the stop ends.
  for (double t : {f.rest_time(), f.rest_time() + 100.0}) {
    EXPECT_LT(timeline.state_at(t).velocity.norm(), 1e-12);
    expect_near(timeline.state_at(t).position, f.position(f.rest_time()), 1e-9, "rest");
  }
  // Full speed in the middle of the primitive (past its ramp).
  expect_near(timeline.state_at(f.t0 + 1.9).velocity, f.world_u(), 1e-9, "cruise velocity");
}

TEST(MotionTimeline, TimesBeforeANewCommitStayOnThePreviousMotion) {
  const StraightFlight f;
  const MotionPrimitive p = f.primitive();
  MotionTimeline timeline(f.start_state());
  timeline.commit(p, MotionPrimitive::stopping(p.end(), f.limits, f.timing));
  // Replan at t0 + 1.3 for a plan starting 0.3 s later (the lead): from there the robot turns and slows.
  const double t_new = f.t0 + 1.6;
  const FlatState from = timeline.state_at(t_new);
  const MotionPrimitive p2 = MotionPrimitive::make(from, Action{{1.0, 0.0, 0.0}, 0.5}, f.limits, f.timing);
  const MotionPrimitive q2 = MotionPrimitive::stopping(p2.end(), f.limits, f.timing);
  timeline.commit(p2, q2);
  EXPECT_NEAR(timeline.rest_time(), q2.start().time + q2.duration(), 1e-12);
  for (double t = f.t0 - 0.5; t < t_new; t += 0.05) {
    expect_near(timeline.state_at(t).position, f.position(t), 1e-9, "before the new plan");
  }
  for (double t = t_new; t < t_new + 6.0; t += 0.05) {
    const double into = t - t_new;
    const FlatState want = into <= p2.duration() ? p2.state_at(into)
                                                 : q2.state_at(std::min(into - p2.duration(), q2.duration()));
    expect_near(timeline.state_at(t).position, want.position, 1e-12, "on the new plan");
  }
}

TEST(MotionTimeline, TurningMotionIsTheIntegralOfItsVelocity) {
  // Brute force: integrate the reported world velocity with a fine trapezoid rule over the whole motion,
  // across the primitive -> stop -> hover junctions; the reported positions must follow.
  const StraightFlight f;
  FlatState start = f.start_state();
  start.velocity = {0.8, -0.4, 0.0};  // already moving and turning when the plan starts
  start.yaw_rate = -0.3;
  const MotionPrimitive p = MotionPrimitive::make(start, Action{{1.5, 0.5, -0.2}, 0.5}, f.limits, f.timing);
  const MotionPrimitive q = MotionPrimitive::stopping(p.end(), f.limits, f.timing);
  MotionTimeline timeline(start);
  timeline.commit(p, q);
  const double h = 1e-4;
  Eigen::Vector3d x = timeline.state_at(f.t0).position;
  Eigen::Vector3d v = timeline.state_at(f.t0).velocity;
  expect_near(x, start.position, 1e-12, "start");
  for (double t = f.t0 + h; t <= timeline.rest_time() + 1.0; t += h) {
    const FlatState s = timeline.state_at(t);
    x += 0.5 * h * (v + s.velocity);
    v = s.velocity;
    if (std::fmod(t - f.t0, 0.25) < h)
      expect_near(s.position, x, 1e-6, "t - t0 = " + std::to_string(t - f.t0));
  }
  EXPECT_LT(timeline.state_at(timeline.rest_time() + 1.0).velocity.norm(), 1e-12);
}

TEST(SampleCommitted, HoveringGivesTheRestStateOnly) {
  FlatState start;
  start.position = {4.0, 5.0, 6.0};
  const MotionTimeline timeline(start);
  const auto states = sample_committed(timeline, 77.0, 0.1, 1024);
  ASSERT_EQ(states.size(), 1u);
  EXPECT_EQ(states[0].time, 77.0);
  EXPECT_EQ(states[0].position, start.position);
}

TEST(SampleCommitted, EveryStepWhileMovingThenTheRestState) {
  const StraightFlight f;
  const MotionPrimitive p = f.primitive();
  MotionTimeline timeline(f.start_state());
  timeline.commit(p, MotionPrimitive::stopping(p.end(), f.limits, f.timing));
  for (const double from : {f.t0 - 0.25, f.t0 + 0.05, f.t0 + 2.7}) {
    const double step = 0.1;
    const auto states = sample_committed(timeline, from, step, 1024);
    // Brute force: the sample times k step after from that fall before the rest time.
    std::size_t moving = 0;
    while (from + static_cast<double>(moving) * step < f.rest_time()) ++moving;
    ASSERT_EQ(states.size(), moving + 1) << "from t0 + " << from - f.t0;
    for (std::size_t k = 0; k < moving; ++k) {
      EXPECT_DOUBLE_EQ(states[k].time, from + static_cast<double>(k) * step);
      expect_near(states[k].position, f.position(states[k].time), 1e-9, "sample " + std::to_string(k));
    }
    EXPECT_NEAR(states.back().time, f.rest_time(), 1e-12);
    expect_near(states.back().position, f.position(f.rest_time()), 1e-9, "rest");
    EXPECT_LT(states.back().velocity.norm(), 1e-12);
  }
  // After the rest time: one state, at the rest position and the asked time.
  const auto late = sample_committed(timeline, f.rest_time() + 3.0, 0.1, 1024);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].time, f.rest_time() + 3.0);
  expect_near(late[0].position, f.position(f.rest_time()), 1e-9, "after rest");
}

TEST(SampleCommitted, CutShortAtMaxStatesWithTheRestStateLast) {
  const StraightFlight f;
  const MotionPrimitive p = f.primitive();
  MotionTimeline timeline(f.start_state());
  timeline.commit(p, MotionPrimitive::stopping(p.end(), f.limits, f.timing));
  const auto states = sample_committed(timeline, f.t0, 0.1, 5);
  ASSERT_EQ(states.size(), 5u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(states[k].time, f.t0 + 0.1 * static_cast<double>(k));
  EXPECT_NEAR(states[4].time, f.rest_time(), 1e-12);
  EXPECT_EQ(sample_committed(timeline, f.t0, 0.1, 1).size(), 1u);
  EXPECT_THROW((void)sample_committed(timeline, f.t0, 0.0, 10), std::invalid_argument);
  EXPECT_THROW((void)sample_committed(timeline, f.t0, -0.1, 10), std::invalid_argument);
  EXPECT_THROW((void)sample_committed(timeline, f.t0, 0.1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::robot_agent
