#pragma once
/// @file link_timeline.hpp
/// @brief When a hop's link is up and how long bytes take on it: the rate integrated over the contact
/// windows. Both clocks (discrete-event and real time) ask this one class.

#include <cstdint>

#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {

/// @brief A hop's capacity in time (mission seconds, t >= 0).
class LinkTimeline {
 public:
  explicit LinkTimeline(const HopConfig& hop);

  /// Whether the link is up at @p t (windows are [start, end)).
  [[nodiscard]] bool up(double t) const;
  /// The first time >= @p t at which the link is up (+inf when it never is again).
  [[nodiscard]] double next_up(double t) const;
  /// Seconds of up-time in [0, t].
  [[nodiscard]] double uptime(double t) const;
  /// Wire bytes the link can carry in [t0, t1].
  [[nodiscard]] double capacity_bytes(double t0, double t1) const;
  /// When @p wire_bytes started at @p t0 are through (the transfer pauses outside the windows); +inf when
  /// the windows run out first.
  [[nodiscard]] double finish_time(double t0, double wire_bytes) const;
  [[nodiscard]] double bytes_per_second() const { return bytes_per_s_; }

 private:
  /// Smallest t with uptime(t) >= @p target.
  [[nodiscard]] double inverse_uptime(double target) const;

  ContactPlan plan_;
  double bytes_per_s_;
  double up_per_period_ = 0.0;  // periodic plans: up-time of one period
};

}  // namespace speleo::relay
