#include "speleo/planning/inter_robot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::planning {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("planning: " + field + " " + why);
}

}  // namespace

void InterRobotOptions::validate() const {
  if (!(std::isfinite(robot_radius) && robot_radius > 0.0)) bad("robot_radius", "must be finite and > 0");
  if (!(std::isfinite(robot_height) && robot_height > 0.0)) bad("robot_height", "must be finite and > 0");
  if (!(activation_radius > 0.0)) bad("activation_radius", "must be > 0 (infinity: always active)");
  if (max_cylinders < 1) bad("max_cylinders", "must be >= 1");
}

std::vector<TimedCylinder> cover_with_cylinders(const std::vector<TimedPosition>& trajectory,
                                                const InterRobotOptions& options) {
  std::vector<TimedCylinder> out;
  const std::size_t n = trajectory.size();
  if (n == 0) return out;
  const std::size_t segments = std::max<std::size_t>(1, n - 1);
  const std::size_t groups = std::min(options.max_cylinders, segments);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (std::size_t g = 0; g < groups; ++g) {
    const std::size_t first = g * segments / groups;
    const std::size_t last = std::min(n - 1, (g + 1) * segments / groups);
    Eigen::Vector3d lo = trajectory[first].position, hi = lo;
    for (std::size_t i = first; i <= last; ++i) {
      lo = lo.cwiseMin(trajectory[i].position);
      hi = hi.cwiseMax(trajectory[i].position);
    }
    TimedCylinder c;
    c.centre = 0.5 * (lo + hi);
    double reach_xy = 0.0, reach_z = 0.0;
    for (std::size_t i = first; i <= last; ++i) {
      const Eigen::Vector3d d = trajectory[i].position - c.centre;
      reach_xy = std::max(reach_xy, d.head<2>().norm());
      reach_z = std::max(reach_z, std::abs(d.z()));
    }
    c.radius = options.robot_radius + reach_xy;
    c.half_height = 0.5 * options.robot_height + reach_z;
    c.t0 = g == 0 ? -kInf : trajectory[first].time;
    c.t1 = g + 1 == groups ? kInf : trajectory[last].time;
    out.push_back(c);
  }
  return out;
}

bool cylinders_overlap(const TimedCylinder& a, const TimedCylinder& b) {
  if (a.t1 < b.t0 || b.t1 < a.t0) return false;
  const Eigen::Vector3d d = a.centre - b.centre;
  const double r = a.radius + b.radius;
  return d.head<2>().squaredNorm() < r * r && std::abs(d.z()) < a.half_height + b.half_height;
}

std::vector<TimedPosition> timed_positions(const MotionPrimitive& primitive,
                                           const MotionPrimitive& stopping) {
  std::vector<TimedPosition> out;
  out.reserve(primitive.samples().size() + stopping.samples().size());
  for (const FlatState& s : primitive.samples()) out.push_back({s.time, s.position});
  for (std::size_t i = 1; i < stopping.samples().size(); ++i) {  // its first sample is the primitive's end
    out.push_back({stopping.samples()[i].time, stopping.samples()[i].position});
  }
  return out;
}

InterRobotChecker::InterRobotChecker(const InterRobotOptions& options, const RobotRank& own,
                                     const Eigen::Vector3d& own_position,
                                     const std::vector<PeerTrajectory>& peers)
    : options_(options) {
  options_.validate();
  for (const PeerTrajectory& peer : peers) {
    const bool higher = peer.rank < own;
    const bool lower = own < peer.rank && options_.avoid_lower_ranked;
    const bool near =
        !peer.latest_position || (*peer.latest_position - own_position).norm() <= options_.activation_radius;
    // A lower-ranked peer without a shared trajectory is held where its odometry last put it.
    std::vector<TimedPosition> held;
    if (lower && peer.trajectory.empty() && peer.latest_position)
      held.push_back({0.0, *peer.latest_position});
    const std::vector<TimedPosition>& trajectory = held.empty() ? peer.trajectory : held;
    if (!(higher || lower) || !near || trajectory.empty()) {
      ++stats_.peers_ignored;
      continue;
    }
    ++stats_.peers_active;
    if (lower) ++stats_.lower_active;
    peers_.push_back(cover_with_cylinders(trajectory, options_));
  }
}

bool InterRobotChecker::trajectory_free(const std::vector<TimedPosition>& trajectory) {
  ++stats_.candidates;
  if (peers_.empty()) return true;
  const std::vector<TimedCylinder> own = cover_with_cylinders(trajectory, options_);
  for (const std::vector<TimedCylinder>& peer : peers_) {
    for (const TimedCylinder& a : own) {
      for (const TimedCylinder& b : peer) {
        ++stats_.cylinder_checks;
        if (cylinders_overlap(a, b)) {
          ++stats_.conflicts;
          return false;
        }
      }
    }
  }
  return true;
}

bool InterRobotChecker::candidate_free(const MotionPrimitive& primitive, const MotionPrimitive& stopping) {
  return trajectory_free(timed_positions(primitive, stopping));
}

}  // namespace speleo::planning
