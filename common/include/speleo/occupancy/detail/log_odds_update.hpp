#pragma once
/// @file log_odds_update.hpp
/// @brief One cell's log-odds update with OctoMap's semantics, shared by the dense grid and the block-sparse
/// map so the two stay bit-identical by construction.

namespace speleo::occupancy::detail {

/// octomap::OccupancyOcTreeBase::updateNode: an early abort at the clamp (the value is left as it is), then
/// add the hit or miss increment and clamp. Returns the new value; equal to @p before when nothing changes.
[[nodiscard]] inline float updated_log_odds(float before, bool hit, float hit_increment, float miss_increment,
                                            float clamp_min, float clamp_max) {
  if (hit ? before >= clamp_max : before <= clamp_min) return before;
  const float v = before + (hit ? hit_increment : miss_increment);
  if (v < clamp_min) return clamp_min;
  if (v > clamp_max) return clamp_max;
  return v;
}

}  // namespace speleo::occupancy::detail
