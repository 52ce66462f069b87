#pragma once
/// @file planner_yaml.hpp
/// @brief The `planner:` section of a robot config or mission file -> the exploring robot's options
/// (explorer.hpp), field by field. Header-only like speleo/io/yaml_fields.hpp, so that the robot agent and
/// the mission launcher (which links no service) validate the same section the same way; users link
/// yaml-cpp.
///
/// ```yaml
/// planner:
///   budget: 200               # MCTS iterations per planning cycle
///   horizon: 6.0              # seconds (three 2 s primitives)
///   exploration: 0.7          # UCT constant
///   rollout: true
///   replan_period: 1.0        # seconds of the team clock (1 Hz)
///   priority: 0               # inter-robot rank: lower first, ties by robot id
///   robot_radius: 0.4         # cylinder model of the inter-robot check, metres
///   robot_height: 0.6
///   activation_radius: 12.0   # peers checked only within this distance
///   max_cylinders: 8          # per shared trajectory
///   collision_radius: 0.5     # clearance to the grid's blocking voxels (robot + sampling + voxel margin)
///   unknown: free             # free | occupied: whether unknown voxels block
///   sensor_range: 5.0         # metres along each CSQMI beam
///   beam_stride: 32           # every stride-th pixel of the 320x240 camera
///   speeds_xy: [0, 1, 2]      # the library's forward speeds, m/s
///   limits: {max_speed_xy: 2.0, max_speed_unknown: 1.0, max_speed_z: 0.25, max_yaw_rate: 0.5,
///            max_acceleration: 2.0, max_yaw_acceleration: 1.0}
///   seed: 1                   # planner's random choices (cycle k uses seed + k)
///   lead_s: 0.3               # plan from the state this far ahead (the planning time it allows)
///   # the explorer's knobs (explorer.hpp, inter_robot.hpp)
///   avoid_lower_ranked: true  # also keep clear of lower-ranked peers' committed motions
///   stop_without_plan: true   # no safe plan: stop now along the checked stopping primitive
///   emergency_stop: true      # no safe plan nor stop, and the committed motion blocked: stop anyway
///   known_vertical_motion: true  # no climbing / descending into voxels never seen
///   # the primitive library (primitive_library.hpp); every list 1..16 values
///   headings: [0.0]           # radians from body x, each |h| <= 4 pi
///   speeds_z: [-0.25, 0, 0.25]  # m/s, each |v| <= limits.max_speed_z
///   yaw_rates: [-0.5, 0, 0.5]   # rad/s, each |w| <= limits.max_yaw_rate
///   unknown_lookahead: 2.0    # metres ahead checked for unknown space (speed_policy.hpp)
///   timing: {duration: 2.0, sample_dt: 0.1, min_ramp: 0.2}  # seconds; horizon >= duration >= replan_period
///   # the CSQMI reward (information_reward.hpp)
///   information: {sigma: 0.05, truncation_sigmas: 3.0, clamped_cells_known: true, redundant_fraction: 0.5,
///                 view_dt: 1.0}
/// ```
///
/// Every field is optional (absent: the default above); an unknown field, a value of the wrong type or out
/// of range, and a combination that does not hold (speeds_z beyond max_speed_z, horizon shorter than a
/// primitive, replan_period longer than one) are refused naming the field.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "speleo/io/yaml_fields.hpp"
#include "speleo/planning/planner_config.hpp"

namespace speleo::planning {

namespace detail {

inline void read_limits(const io::yaml::Fields& f, MotionLimits& l) {
  f.only({"max_speed_xy", "max_speed_unknown", "max_speed_z", "max_yaw_rate", "max_acceleration",
          "max_yaw_acceleration"});
  l.max_speed_xy = f.number("max_speed_xy", l.max_speed_xy, 0.01, 20.0);
  l.max_speed_unknown = f.number("max_speed_unknown", l.max_speed_unknown, 0.01, 20.0);
  if (l.max_speed_unknown > l.max_speed_xy) f.fail("max_speed_unknown", "must not exceed max_speed_xy");
  l.max_speed_z = f.number("max_speed_z", l.max_speed_z, 0.01, 10.0);
  l.max_yaw_rate = f.number("max_yaw_rate", l.max_yaw_rate, 0.01, 10.0);
  l.max_acceleration = f.number("max_acceleration", l.max_acceleration, 0.01, 50.0);
  l.max_yaw_acceleration = f.number("max_yaw_acceleration", l.max_yaw_acceleration, 0.01, 50.0);
}

inline void read_timing(const io::yaml::Fields& f, PrimitiveTiming& t) {
  f.only({"duration", "sample_dt", "min_ramp"});
  t.duration = f.number("duration", t.duration, 0.1, 60.0);
  t.sample_dt = f.number("sample_dt", t.sample_dt, 0.001, t.duration);
  t.min_ramp = f.number("min_ramp", t.min_ramp, 0.001, 60.0);
}

inline void read_information(const io::yaml::Fields& f, InformationOptions& o) {
  f.only({"sigma", "truncation_sigmas", "clamped_cells_known", "redundant_fraction", "view_dt"});
  o.sigma = f.number("sigma", o.sigma, 1e-4, 10.0);
  o.truncation_sigmas = f.number("truncation_sigmas", o.truncation_sigmas, -1.0, 100.0);
  o.clamped_cells_known = f.boolean("clamped_cells_known", o.clamped_cells_known);
  o.redundant_fraction = f.number("redundant_fraction", o.redundant_fraction, 0.0, 1e6);
  o.view_dt = f.number("view_dt", o.view_dt, 0.01, 60.0);
}

/// A list field of 1..16 values, each |v| <= @p bound (and >= 0 with @p non_negative); absent: @p values.
inline void read_list(const io::yaml::Fields& f, const std::string& key, double bound, bool non_negative,
                      const std::string& bound_name, std::vector<double>& values) {
  if (f.has(key)) values = f.numbers(key, 1, 16);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    const std::string at = key + "[" + std::to_string(i) + "]";
    if (non_negative && v < 0.0) f.fail(at, "must be >= 0, got " + std::to_string(v));
    if (std::abs(v) > bound + 1e-12)
      f.fail(at,
             "must be within " + bound_name + " (" + std::to_string(bound) + "), got " + std::to_string(v));
  }
}

}  // namespace detail

/// Reads @p f (the `planner:` mapping; absent: the defaults) into a PlannerConfig.
/// @throws io::ReadError naming the file and the field ("planner.budget: must be in [1, 100000], got 0").
[[nodiscard]] inline PlannerConfig read_planner_config(const io::yaml::Fields& f) {
  f.only({"budget",
          "horizon",
          "exploration",
          "rollout",
          "replan_period",
          "priority",
          "robot_radius",
          "robot_height",
          "activation_radius",
          "max_cylinders",
          "collision_radius",
          "unknown",
          "sensor_range",
          "beam_stride",
          "speeds_xy",
          "limits",
          "seed",
          "lead_s",
          "stagger",
          "avoid_lower_ranked",
          "stop_without_plan",
          "emergency_stop",
          "known_vertical_motion",
          "headings",
          "speeds_z",
          "yaw_rates",
          "unknown_lookahead",
          "timing",
          "information"});
  PlannerConfig c;
  PlannerOptions& p = c.explorer.planner;
  InterRobotOptions& r = c.explorer.inter_robot;
  PrimitiveLibraryOptions& lib = p.library;
  p.budget = static_cast<std::size_t>(f.integer("budget", static_cast<std::int64_t>(p.budget), 1, 100000));
  detail::read_timing(f.child("timing"), lib.timing);
  const double duration = lib.timing.duration;
  p.horizon = f.number("horizon", p.horizon, 0.1, 60.0);
  if (p.horizon < duration)
    f.fail("horizon", "must be at least timing.duration (" + std::to_string(duration) + ")");
  p.exploration = f.number("exploration", p.exploration, 0.0, 100.0);
  p.rollout = f.boolean("rollout", p.rollout);
  p.replan_period = f.number("replan_period", p.replan_period, 0.05, 60.0);
  if (p.replan_period > duration)
    f.fail("replan_period", "must not exceed timing.duration (" + std::to_string(duration) + ")");
  c.explorer.rank.priority = static_cast<int>(f.integer("priority", c.explorer.rank.priority, -1000, 1000));
  r.robot_radius = f.number("robot_radius", r.robot_radius, 0.01, 10.0);
  r.robot_height = f.number("robot_height", r.robot_height, 0.01, 10.0);
  r.activation_radius = f.number("activation_radius", r.activation_radius, 0.0, 1000.0);
  r.max_cylinders = static_cast<std::size_t>(
      f.integer("max_cylinders", static_cast<std::int64_t>(r.max_cylinders), 1, 1000));
  p.collision.radius = f.number("collision_radius", p.collision.radius, 0.01, 10.0);
  const std::string unknown = f.text("unknown", "free");
  if (unknown == "free") {
    p.collision.unknown = UnknownPolicy::free;
  } else if (unknown == "occupied") {
    p.collision.unknown = UnknownPolicy::occupied;
  } else {
    f.fail("unknown", "expected free or occupied, got '" + unknown + "'");
  }
  p.sensor.max_range = f.number("sensor_range", p.sensor.max_range, 0.1, 100.0);
  const int image = std::min(p.sensor.intrinsics.width, p.sensor.intrinsics.height);  // the 320x240 camera
  p.sensor.beam_stride = static_cast<int>(f.integer("beam_stride", p.sensor.beam_stride, 1, image));
  detail::read_limits(f.child("limits"), p.limits);
  detail::read_list(f, "speeds_xy", p.limits.max_speed_xy, true, "limits.max_speed_xy", lib.speeds_xy);
  detail::read_list(f, "headings", 4.0 * M_PI, false, "4 pi", lib.headings);
  detail::read_list(f, "speeds_z", p.limits.max_speed_z, false, "limits.max_speed_z", lib.speeds_z);
  detail::read_list(f, "yaw_rates", p.limits.max_yaw_rate, false, "limits.max_yaw_rate", lib.yaw_rates);
  lib.unknown_lookahead = f.number("unknown_lookahead", lib.unknown_lookahead, 0.01, 100.0);
  detail::read_information(f.child("information"), p.information);
  r.avoid_lower_ranked = f.boolean("avoid_lower_ranked", r.avoid_lower_ranked);
  c.explorer.stop_without_plan = f.boolean("stop_without_plan", c.explorer.stop_without_plan);
  c.explorer.emergency_stop = f.boolean("emergency_stop", c.explorer.emergency_stop);
  c.explorer.known_vertical_motion = f.boolean("known_vertical_motion", c.explorer.known_vertical_motion);
  c.seed = static_cast<std::uint64_t>(f.integer("seed", static_cast<std::int64_t>(c.seed), 0, INT64_MAX));
  c.lead_s = f.number("lead_s", c.lead_s, 0.0, 0.9 * p.replan_period);
  c.stagger = f.boolean("stagger", c.stagger);
  try {
    c.explorer.validate();
  } catch (const std::invalid_argument& e) {
    f.fail("", e.what());  // a combination the field checks above cannot see (e.g. horizon < duration)
  }
  return c;
}

}  // namespace speleo::planning
