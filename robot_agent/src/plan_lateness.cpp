/// @file plan_lateness.cpp
/// @brief Planning rounds against their slots; nearest-rank percentiles.

#include "speleo/robot_agent/plan_lateness.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace speleo::robot_agent {

PlanRound plan_round(double oldest_slot, double period, double ahead, double done) {
  if (!(std::isfinite(period) && period > 0.0)) throw std::invalid_argument("plan_round: period must be > 0");
  if (!(ahead >= oldest_slot - 1e-9)) throw std::invalid_argument("plan_round: ahead is before the slot");
  PlanRound r;
  // Slots are oldest + k period; the 1e-9 keeps an `ahead` landing on a slot from rounding below it.
  r.skipped = static_cast<std::uint64_t>(std::max(0.0, std::floor((ahead - oldest_slot) / period + 1e-9)));
  r.slot = oldest_slot + static_cast<double>(r.skipped) * period;
  r.lateness_s = std::max(0.0, std::max(ahead, done) - r.slot);
  return r;
}

double percentile(std::vector<double> values, double q) {
  if (!(q > 0.0 && q <= 1.0)) throw std::invalid_argument("percentile: q must be in (0, 1]");
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()) - 1e-9);
  const std::size_t k = static_cast<std::size_t>(std::max(1.0, rank)) - 1;
  return values[std::min(k, values.size() - 1)];
}

}  // namespace speleo::robot_agent
