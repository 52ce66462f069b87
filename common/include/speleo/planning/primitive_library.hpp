#pragma once
/// @file primitive_library.hpp
/// @brief The library of actions the planner chooses from, and the primitive each gives from a state.
///
/// Actions are every combination of an xy speed, a heading of that velocity relative to the body x axis,
/// a vertical speed and a yaw rate (speed 0 once, whatever the heading). With the defaults: xy speeds
/// {0, 1, 2} m/s forward, vz {-0.25, 0, 0.25} m/s, yaw rates {-0.5, 0, 0.5} rad/s: 27 actions, each a
/// 2 s primitive. Forward motion while yawing traces an arc, as the action space of Goel et al. (2019).
///
/// From a given state and grid an action's primitive is slowed to max_speed_unknown in xy when at full
/// speed some sampled state would head into unknown space faster (speed_policy.hpp); when even the slowed
/// primitive breaks the limit (a fast start still ramping down) the action is unavailable there.

#include <cstddef>
#include <optional>
#include <vector>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/motion_limits.hpp"
#include "speleo/planning/motion_primitive.hpp"

namespace speleo::planning {

struct PrimitiveLibraryOptions {
  std::vector<double> speeds_xy = {0.0, 1.0, 2.0};    ///< m/s, each in [0, max_speed_xy]
  std::vector<double> headings = {0.0};               ///< radians from body x (0: forward)
  std::vector<double> speeds_z = {-0.25, 0.0, 0.25};  ///< m/s, each within max_speed_z
  std::vector<double> yaw_rates = {-0.5, 0.0, 0.5};   ///< rad/s, each within max_yaw_rate
  PrimitiveTiming timing;                             ///< 2 s primitives sampled every 0.1 s
  double unknown_lookahead = 2.0;                     ///< metres, see speed_policy.hpp

  /// @throws std::invalid_argument naming the first bad field (a list empty, a value outside @p limits).
  void validate(const MotionLimits& limits) const;
};

class PrimitiveLibrary {
 public:
  /// @throws std::invalid_argument when the options or limits are invalid.
  explicit PrimitiveLibrary(const PrimitiveLibraryOptions& options = {}, const MotionLimits& limits = {});

  [[nodiscard]] const PrimitiveLibraryOptions& options() const { return options_; }
  [[nodiscard]] const MotionLimits& limits() const { return limits_; }
  [[nodiscard]] const std::vector<Action>& actions() const { return actions_; }
  [[nodiscard]] std::size_t size() const { return actions_.size(); }

  /// The primitive of action @p action from @p start on @p grid, slowed toward unknown space as the file
  /// comment says; nothing when the action is unavailable from this state.
  [[nodiscard]] std::optional<MotionPrimitive> primitive(const FlatState& start, std::size_t action,
                                                         const occupancy::OccupancyGrid& grid) const;
  /// The primitive of @p action from @p start, ignoring the unknown-space limit.
  [[nodiscard]] MotionPrimitive unchecked(const FlatState& start, const Action& action) const;
  /// The stopping primitive from @p start.
  [[nodiscard]] MotionPrimitive stopping(const FlatState& start) const;

 private:
  PrimitiveLibraryOptions options_;
  MotionLimits limits_;
  std::vector<Action> actions_;
};

}  // namespace speleo::planning
