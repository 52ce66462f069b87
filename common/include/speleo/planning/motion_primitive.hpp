#pragma once
/// @file motion_primitive.hpp
/// @brief Motion primitives: smooth velocity ramps from a start state to a body-frame velocity and yaw
/// rate, held for a fixed duration, and the stopping primitive that brings any state to hover.
///
/// A primitive from start state s0 toward action (v_b1, w1) over duration T: with x = t / tau and
/// the smoothstep r(x) = 3x^2 - 2x^3 (r = 1 for x >= 1),
///   v_body(t)  = v_b0 + r(x) (v_b1 - v_b0),      v_b0 = R(yaw0)^T v_world(0)
///   yaw_rate(t) = w0 + r(x) (w1 - w0),           yaw(t) = yaw0 + integral (closed form)
///   v_world(t) = R(yaw(t)) v_body(t),             position(t) = integral of v_world (Simpson's rule)
/// so the robot turns along an arc while the body-frame velocity is held. The ramp time
/// tau = max(min_ramp, 1.5 |dv| / max_acceleration, 1.5 |dw| / max_yaw_acceleration) keeps the ramp's peak
/// rates within MotionLimits (1.5 is the smoothstep's peak slope); tau may exceed T, in which case the
/// primitive ends mid-ramp and the next one ramps on from there.
///
/// Every sampled state is a convex combination of the start and target (in the body frame), so when both
/// satisfy a convex limit (|v_xy| <= a, |v_z| <= b, |w| <= c) every sample does too.
///
/// The stopping primitive is the same ramp toward zero velocity and zero yaw rate, lasting exactly tau.

#include <vector>

#include <Eigen/Core>

#include "speleo/planning/flat_state.hpp"
#include "speleo/planning/motion_limits.hpp"

namespace speleo::planning {

/// Target of a primitive: velocity in the body frame (x forward, y left, z up) and the yaw rate.
struct Action {
  Eigen::Vector3d body_velocity = Eigen::Vector3d::Zero();  ///< m/s
  double yaw_rate = 0.0;                                    ///< rad/s
  /// Whether the action lies within the speed limits (xy, z, yaw rate) of @p limits.
  [[nodiscard]] bool within(const MotionLimits& limits) const;
};

/// How primitives are timed and sampled.
struct PrimitiveTiming {
  double duration = 2.0;   ///< seconds (the paper's 2 s per tree depth)
  double sample_dt = 0.1;  ///< spacing of the sampled states, seconds (the last interval may be shorter)
  double min_ramp = 0.2;   ///< shortest ramp, seconds
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// @brief One primitive: its start, target, timing and sampled states (start and end included).
class MotionPrimitive {
 public:
  MotionPrimitive() = default;
  /// The primitive from @p start toward @p target for @p timing.duration.
  [[nodiscard]] static MotionPrimitive make(const FlatState& start, const Action& target,
                                            const MotionLimits& limits, const PrimitiveTiming& timing);
  /// The stopping primitive from @p start: ramp to hover, lasting the ramp time.
  [[nodiscard]] static MotionPrimitive stopping(const FlatState& start, const MotionLimits& limits,
                                                const PrimitiveTiming& timing);

  /// The state @p t seconds after the start (0 <= t <= duration; clamped), integrated afresh.
  [[nodiscard]] FlatState state_at(double t) const;

  [[nodiscard]] const FlatState& start() const { return start_; }
  [[nodiscard]] const FlatState& end() const { return samples_.back(); }
  [[nodiscard]] const Action& target() const { return target_; }
  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] double ramp_time() const { return ramp_; }
  [[nodiscard]] bool is_stopping() const { return stopping_; }
  /// States every timing.sample_dt from the start, then the end state.
  [[nodiscard]] const std::vector<FlatState>& samples() const { return samples_; }

 private:
  /// Start, target and ramp time set; no duration or samples yet.
  [[nodiscard]] static MotionPrimitive ramp_to(const FlatState& start, const Action& target,
                                               const MotionLimits& limits, const PrimitiveTiming& timing);
  void sample(double sample_dt);
  /// Body velocity and yaw rate at t (the ramp), yaw at t (closed form).
  void profile(double t, Eigen::Vector3d& body_velocity, double& yaw_rate, double& yaw) const;
  [[nodiscard]] Eigen::Vector3d world_velocity(double t) const;

  FlatState start_;
  Action target_;
  Eigen::Vector3d start_body_velocity_ = Eigen::Vector3d::Zero();
  double duration_ = 0.0;
  double ramp_ = 0.0;
  bool stopping_ = false;
  std::vector<FlatState> samples_;
};

}  // namespace speleo::planning
