#pragma once
/// @file ground_contact.hpp
/// @brief The exploration harness's ground-truth collision counts, shared by its fast mode
/// (exploration_team.cpp, every 0.1 s step) and the scoring of real missions (speleo-bench explore --mode
/// dds | tc, from the robots' own flown.csv): a robot's body against the cave mesh, and pairs of robots
/// against each other.
///
/// Cave: a move from `from` to `to` is a contact when the centre's segment crosses the mesh, or when a wall
/// is closer than the body radius to `to` along any of the 26 directions towards a voxel's neighbours (the
/// clearance is the nearest such wall, at most kProbeRangeM). Robots: bodies overlap when the centres are
/// closer than twice the body radius; the planner's cylinder model (planning::InterRobotOptions) is
/// violated when they are within 2 x robot_radius horizontally and robot_height vertically.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "speleo/sim/ray_scene.hpp"

namespace speleo::explore {

inline constexpr double kProbeRangeM = 2.0;

struct CaveContact {
  bool hit = false;
  double clearance_m = kProbeRangeM;  ///< nearest wall along the 26 probes from the end point
};

/// @brief Checks robot moves against one cave (the scene must outlive it).
class CaveContactCheck {
 public:
  CaveContactCheck(const sim::RayScene& scene, double body_radius_m);
  [[nodiscard]] CaveContact check(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

 private:
  const sim::RayScene& scene_;
  double body_radius_m_;
  std::vector<Eigen::Vector3d> probes_;
};

struct PairContact {
  double distance_m = 0.0;
  bool bodies_overlap = false;
  bool inside_cylinders = false;
};

/// Cylinders of radius @p cylinder_radius_m and height @p cylinder_height_m (the planner's model).
[[nodiscard]] PairContact pair_contact(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       double body_radius_m, double cylinder_radius_m,
                                       double cylinder_height_m);

/// @brief The counts over a whole trial of paths sampled at common times.
struct ContactCounts {
  std::size_t cave_collisions = 0;      ///< robot-samples in contact with the cave
  std::size_t robot_collisions = 0;     ///< pair-samples with bodies overlapping
  std::size_t cylinder_violations = 0;  ///< pair-samples inside the planner's cylinder model
  double min_robot_distance_m = std::numeric_limits<double>::infinity();
  std::vector<double> min_wall_clearance_m;  ///< per robot
  std::vector<std::size_t> robot_cave_collisions;
  std::vector<double> first_collision_time;  ///< per robot, the sample's time; < 0: none
  std::vector<Eigen::Vector3d> first_collision_position;
};

/// @p paths[robot][k]: the position at @p times[k] (every path as long as @p times). The first sample of
/// each path is checked as a move from itself.
/// @throws std::invalid_argument when a path's length differs from times'.
[[nodiscard]] ContactCounts count_contacts(const CaveContactCheck& cave,
                                           const std::vector<std::vector<Eigen::Vector3d>>& paths,
                                           const std::vector<double>& times, double body_radius_m,
                                           double cylinder_radius_m, double cylinder_height_m);

/// @brief A time-stamped position (a robot's flown.csv row: team seconds, mission-frame position).
struct PathPoint {
  double t = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

/// Positions at @p times (ascending) by linear interpolation of @p path (times ascending), held at the
/// first point before it and at the last after it. @throws std::invalid_argument when @p path is empty.
[[nodiscard]] std::vector<Eigen::Vector3d> resample_path(const std::vector<PathPoint>& path,
                                                         const std::vector<double>& times);

}  // namespace speleo::explore
