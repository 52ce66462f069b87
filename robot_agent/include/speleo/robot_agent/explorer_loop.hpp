#pragma once
/// @file explorer_loop.hpp
/// @brief An exploring robot's planning thread (§2.2): the DDS-free explorer (speleo/planning/explorer.hpp)
/// driven by the team clock, planning on a copy of the robot's local occupancy grid (the one the grid
/// worker builds from own and peers' keyframes), with peers' shared trajectories for the inter-robot check,
/// and its committed motion published on speleo/trajectories and into the MotionTimeline that the frame
/// source renders from and the odometry thread reports.
///
/// Cycle. A recorder thread samples the robot's pose every tick (100 ms wall: the flown log, distance
/// flown), whether or not a plan is being made. Every tick the planning thread checks: when a replan is due
/// (every replan_period of team time) and the grid holds at least one own keyframe, it copies the grid (under
/// the grid worker's lock, so the worker keeps its thread and its order), and plans from the state the robot
/// will be in lead_s later; the plan starts there, so the motion before it is not rewritten. A plan that
/// takes longer than lead_s is counted late (its start is then already past and the robot's reported pose
/// moves by the difference of the two motions over the overrun). When no safe plan exists the committed
/// motion is kept: the robot finishes its primitive and stops. After duration_s of team time it plans no more
/// and comes to rest. Each round's lateness against its 1 Hz slot (plan_lateness.hpp) goes into stats.json
/// (`plan_lateness_s`: p50, p99, max; `plan_slots_skipped`).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/explorer.hpp"
#include "speleo/planning/planner_config.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/team_clock.hpp"
#include "speleo/robot_agent/trajectory_exchange.hpp"

namespace speleo::robot_agent {

struct ExplorerLoopOptions {
  planning::PlannerConfig planner;
  double duration_s = 60.0;  ///< team seconds of planning from start()
  TeamClock clock;
  geometry::Pose map_in_mission;  ///< the robot's start transform (for the flown log)
  double tick_s = 0.1;            ///< wall seconds between ticks
};

class ExplorerLoop {
 public:
  /// Fills @p grid with a copy of the local grid; false while the grid is not ready to plan on.
  using GridSnapshot = std::function<bool(occupancy::OccupancyGrid& grid)>;

  /// @p start: the robot's start state (map frame; its time is replaced by the team clock's now).
  /// @throws std::invalid_argument on bad options; std::runtime_error when DDS refuses an entity.
  ExplorerLoop(ExplorerLoopOptions options, const planning::FlatState& start,
               std::shared_ptr<MotionTimeline> motion, qos::Participant& participant, std::uint32_t own_id,
               std::map<std::uint32_t, ExchangePeer> peers, GridSnapshot snapshot);
  ~ExplorerLoop();
  ExplorerLoop(const ExplorerLoop&) = delete;
  ExplorerLoop& operator=(const ExplorerLoop&) = delete;

  void start();
  void stop();
  /// The `explore` section of stats.json.
  [[nodiscard]] nlohmann::json stats_json() const;
  /// The flown log: `unix_s,team_s,x,y,z,yaw` (mission frame, one row per tick), written atomically.
  void write_flown(const std::filesystem::path& file) const;

 private:
  struct Sample {
    double unix_s, team_s;
    Eigen::Vector3d position;  ///< mission frame
    double yaw;                ///< mission frame
  };
  void run();
  void run_recorder();
  void record(double team_now);
  void cycle(double team_now);

  ExplorerLoopOptions options_;
  std::shared_ptr<MotionTimeline> motion_;
  TrajectoryExchange exchange_;
  GridSnapshot snapshot_;
  planning::Explorer explorer_;  // the thread's only
  occupancy::OccupancyGrid grid_copy_;
  double end_time_ = 0.0;

  mutable std::mutex mutex_;  // what follows, and the stop flag
  std::condition_variable wake_;
  bool stop_ = false;
  std::vector<Sample> flown_;
  double distance_m_ = 0.0;
  std::uint64_t late_ = 0, waits_for_map_ = 0;
  bool finished_ = false;
  std::vector<double> plan_wall_ms_, plan_cpu_ms_;
  std::vector<double> lateness_s_;       // each round against its slot (plan_lateness.hpp)
  std::vector<double> peer_plan_age_s_;  // each peer's newest known plan's age, at each cycle
  std::uint64_t skipped_slots_ = 0;
  planning::ExplorerStats explorer_stats_;
  std::thread thread_;
  std::thread recorder_;
};

}  // namespace speleo::robot_agent
