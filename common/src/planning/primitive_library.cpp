#include "speleo/planning/primitive_library.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "speleo/planning/speed_policy.hpp"

namespace speleo::planning {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("planning: " + field + " " + why);
}

void check_list(const std::vector<double>& values, const char* field, double bound, bool non_negative) {
  if (values.empty()) bad(field, "must not be empty");
  for (double v : values) {
    if (!std::isfinite(v)) bad(field, "must hold finite values");
    if (std::abs(v) > bound + 1e-12)
      bad(field, "value " + std::to_string(v) + " exceeds the limit " + std::to_string(bound));
    if (non_negative && v < 0.0) bad(field, "values must be >= 0");
  }
}

}  // namespace

void PrimitiveLibraryOptions::validate(const MotionLimits& limits) const {
  limits.validate();
  check_list(speeds_xy, "speeds_xy", limits.max_speed_xy, true);
  check_list(headings, "headings", 4.0 * M_PI, false);
  check_list(speeds_z, "speeds_z", limits.max_speed_z, false);
  check_list(yaw_rates, "yaw_rates", limits.max_yaw_rate, false);
  timing.validate();
  if (!(std::isfinite(unknown_lookahead) && unknown_lookahead > 0.0)) {
    bad("unknown_lookahead", "must be finite and > 0");
  }
}

PrimitiveLibrary::PrimitiveLibrary(const PrimitiveLibraryOptions& options, const MotionLimits& limits)
    : options_(options), limits_(limits) {
  options_.validate(limits_);
  for (double speed : options_.speeds_xy) {
    for (std::size_t h = 0; h < options_.headings.size(); ++h) {
      if (speed == 0.0 && h > 0) break;  // one zero-speed set, whatever the heading
      const double heading = options_.headings[h];
      for (double vz : options_.speeds_z) {
        for (double w : options_.yaw_rates) {
          Action a;
          a.body_velocity = Eigen::Vector3d(speed * std::cos(heading), speed * std::sin(heading), vz);
          a.yaw_rate = w;
          actions_.push_back(a);
        }
      }
    }
  }
}

MotionPrimitive PrimitiveLibrary::unchecked(const FlatState& start, const Action& action) const {
  return MotionPrimitive::make(start, action, limits_, options_.timing);
}

std::optional<MotionPrimitive> PrimitiveLibrary::primitive(const FlatState& start, std::size_t action,
                                                           const occupancy::OccupancyGrid& grid) const {
  const Action& a = actions_.at(action);
  MotionPrimitive p = unchecked(start, a);
  if (respects_unknown_limit(grid, p, limits_, options_.unknown_lookahead)) return p;
  const double speed = a.body_velocity.head<2>().norm();
  if (speed <= limits_.max_speed_unknown) return std::nullopt;  // slowing the target changes nothing
  Action slowed = a;
  slowed.body_velocity.head<2>() *= limits_.max_speed_unknown / speed;
  p = unchecked(start, slowed);
  if (respects_unknown_limit(grid, p, limits_, options_.unknown_lookahead)) return p;
  return std::nullopt;
}

MotionPrimitive PrimitiveLibrary::stopping(const FlatState& start) const {
  return MotionPrimitive::stopping(start, limits_, options_.timing);
}

}  // namespace speleo::planning
