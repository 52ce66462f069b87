#pragma once
/// @file motion_timeline.hpp
/// @brief Where an exploring robot is at any moment of the team clock: the motion it has committed to
/// (a primitive, then its stopping primitive, then hover where that stops; explorer.hpp), kept beside the
/// motion it replaced, so that the pose is defined for every time. Thread-safe: the explorer thread
/// commits, the frame loop, the odometry thread and DDS callbacks read.
///
/// A plan committed at cycle time t starts at t + lead (planner_config.hpp): before its start the robot
/// is still on the previous motion, which the timeline keeps for those times.

#include <cstddef>
#include <mutex>
#include <vector>

#include "speleo/planning/flat_state.hpp"
#include "speleo/planning/motion_primitive.hpp"

namespace speleo::robot_agent {

class MotionTimeline {
 public:
  /// Hovering at @p start (its time is ignored: hover holds at every time).
  explicit MotionTimeline(const planning::FlatState& start);

  /// From @p primitive.start().time on, the robot flies @p primitive, then @p stopping (which starts
  /// where and when @p primitive ends), then hovers.
  void commit(const planning::MotionPrimitive& primitive, const planning::MotionPrimitive& stopping);
  /// The state at team time @p t (its `time` field set to @p t).
  [[nodiscard]] planning::FlatState state_at(double t) const;
  /// Team time at which the committed motion comes to rest (-infinity while hovering at the start).
  [[nodiscard]] double rest_time() const;

 private:
  struct Motion {
    bool hover = true;
    planning::FlatState rest;  ///< hover state (start), or the stopping primitive's end
    planning::MotionPrimitive primitive, stopping;
  };
  [[nodiscard]] static planning::FlatState evaluate(const Motion& m, double t);

  mutable std::mutex mutex_;
  Motion previous_, current_;
};

/// The committed motion of @p motion from team time @p from on, as shared with peers: a state every
/// @p step seconds while it moves (from, from + step, ... before its rest time), then the state where it
/// comes to rest (at the rest time, or at @p from when it already rests). At most @p max_states states
/// (>= 1): a longer motion is cut short, and the rest state is still the last.
/// @throws std::invalid_argument when @p step <= 0 or @p max_states is 0.
[[nodiscard]] std::vector<planning::FlatState> sample_committed(const MotionTimeline& motion, double from,
                                                                double step, std::size_t max_states);

}  // namespace speleo::robot_agent
