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
/// ```

#include <cstdint>
#include <stdexcept>
#include <string>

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

}  // namespace detail

/// Reads @p f (the `planner:` mapping; absent: the defaults) into a PlannerConfig.
/// @throws io::ReadError naming the file and the field ("planner.budget: must be in [1, 100000], got 0").
[[nodiscard]] inline PlannerConfig read_planner_config(const io::yaml::Fields& f) {
  f.only({"budget", "horizon", "exploration", "rollout", "replan_period", "priority", "robot_radius",
          "robot_height", "activation_radius", "max_cylinders", "collision_radius", "unknown", "sensor_range",
          "beam_stride", "speeds_xy", "limits", "seed", "lead_s"});
  PlannerConfig c;
  PlannerOptions& p = c.explorer.planner;
  InterRobotOptions& r = c.explorer.inter_robot;
  p.budget = static_cast<std::size_t>(f.integer("budget", static_cast<std::int64_t>(p.budget), 1, 100000));
  p.horizon = f.number("horizon", p.horizon, 0.1, 60.0);
  p.exploration = f.number("exploration", p.exploration, 0.0, 100.0);
  p.rollout = f.boolean("rollout", p.rollout);
  p.replan_period = f.number("replan_period", p.replan_period, 0.05, 60.0);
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
  p.sensor.beam_stride = static_cast<int>(f.integer("beam_stride", p.sensor.beam_stride, 1, 4096));
  if (f.has("speeds_xy")) p.library.speeds_xy = f.numbers("speeds_xy", 1, 16);
  detail::read_limits(f.child("limits"), p.limits);
  for (double v : p.library.speeds_xy) {
    if (v < 0.0 || v > p.limits.max_speed_xy) f.fail("speeds_xy", "each speed must be in [0, max_speed_xy]");
  }
  c.seed = static_cast<std::uint64_t>(f.integer("seed", static_cast<std::int64_t>(c.seed), 0, INT64_MAX));
  c.lead_s = f.number("lead_s", c.lead_s, 0.0, 0.9 * p.replan_period);
  try {
    c.explorer.validate();
  } catch (const std::invalid_argument& e) {
    f.fail("", e.what());  // a combination the field checks above cannot see (e.g. horizon < duration)
  }
  return c;
}

}  // namespace speleo::planning
