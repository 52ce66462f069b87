#pragma once
/// @file plan_lateness.hpp
/// @brief How late an exploring robot's planning rounds are against their period (issue 8: planning at
/// 1 Hz under load).
///
/// Rounds serve slots s_k = start + k x replan_period of the team clock (planning::Explorer). A round is
/// begun at a tick of the planning thread, for the state at `ahead` (that tick's time + lead_s, at or after
/// its slot), and its plan is ready at `done`. The plan replaces the motion from `ahead` on, but the robot
/// only flies it once it exists, so the round's plan takes effect at max(ahead, done), and its lateness is
///     lateness = max(ahead, done) - s,   s = the latest slot at or before `ahead`.
/// On an idle machine that is below one tick (plus any overrun of lead_s). Slots between the oldest unserved
/// one and s got no round of their own (the thread was starved, or the previous plan overran): `skipped`.

#include <cstdint>
#include <vector>

namespace speleo::robot_agent {

struct PlanRound {
  double slot = 0.0;          ///< s, team seconds
  double lateness_s = 0.0;    ///< max(ahead, done) - s, team seconds (>= 0)
  std::uint64_t skipped = 0;  ///< slots before s that got no round
};

/// The round begun for @p ahead with @p oldest_slot the oldest unserved slot (<= ahead + 1e-9) and plans
/// every @p period (> 0) seconds, ready at @p done. @throws std::invalid_argument on a bad period or order.
[[nodiscard]] PlanRound plan_round(double oldest_slot, double period, double ahead, double done);

/// Nearest-rank percentile (0 < q <= 1) of @p values (sorted or not): the smallest value v with at least
/// q n of the values <= v. 0 for no values.
[[nodiscard]] double percentile(std::vector<double> values, double q);

}  // namespace speleo::robot_agent
