#pragma once
/// @file team_clock.hpp
/// @brief The exploring team's common clock: simulated seconds = unix seconds x time_scale. Every process
/// of a one-machine mission reads the same system clock, so the robots' shared trajectories and odometry
/// stamps (unix nanoseconds on the wire) convert to the same team times.

#include <chrono>
#include <cstdint>

namespace speleo::robot_agent {

struct TeamClock {
  double scale = 1.0;  ///< simulated seconds per wall second

  [[nodiscard]] static double unix_s() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  }
  [[nodiscard]] double now() const { return unix_s() * scale; }
  [[nodiscard]] double from_unix_ns(std::uint64_t ns) const { return 1e-9 * static_cast<double>(ns) * scale; }
  [[nodiscard]] std::uint64_t to_unix_ns(double team) const {
    return static_cast<std::uint64_t>(team / scale * 1e9);
  }
};

}  // namespace speleo::robot_agent
