#pragma once
/// @file coverage_recorder.hpp
/// @brief What an exploring robot records for `speleo-bench explore --mode dds` (issue 8, item 5; the
/// explore input's `coverage_log`): which voxels of the ground-truth lattice its own sensor rays observed,
/// frame by frame (explore::ObservedVoxels: the fast mode's traversal, so both modes score alike), and its
/// map bytes sent and received, once a second. The bench unions the robots' voxels against the ground
/// truth into the team's coverage curve.
///
/// Files (write):
/// - `coverage_frames.csv`: `frame,due_team_s,done_team_s,rays,new_voxels`, one row per processed frame:
///   the team time the frame shows (its due time) and the time its rays had been recorded (later when the
///   robot runs behind); new_voxels: voxels this robot had not observed before;
/// - `observed_voxels.csv`: `frame,index`, one row per voxel, the frame that first observed it (index on the
///   lattice: x fastest, then y, then z, as sim::VoxelGrid);
/// - `link_log.csv`: `team_s,bytes_sent,bytes_received`: the robot's map bytes published (its
///   stats.json bytes_published) and received from its peers (keyframes: serialised sample sizes; change
///   sets: 8 n + 24 per chunk), sampled about once a second.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/explore/coverage_log_yaml.hpp"
#include "speleo/explore/observed_voxels.hpp"
#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/depth_image.hpp"

namespace speleo::robot_agent {

class CoverageRecorder {
 public:
  /// @throws std::invalid_argument from the lattice.
  explicit CoverageRecorder(const explore::CoverageLogOptions& options);

  /// One frame: @p points in the optical frame, @p optical_in_mission the camera's pose in the mission frame.
  void add_frame(std::size_t frame, double due_team_s, double done_team_s,
                 const geometry::Pose& optical_in_mission, const sensors::PointCloud& points);
  /// A sample of the robot's map bytes.
  void add_link_sample(double team_s, std::uint64_t bytes_sent, std::uint64_t bytes_received);

  /// stats.json's `coverage_log` object.
  [[nodiscard]] nlohmann::json stats_json() const;
  /// The three files into @p dir, each written atomically.
  void write(const std::filesystem::path& dir) const;

 private:
  struct FrameRow {
    std::size_t frame;
    double due_team_s, done_team_s;
    std::size_t rays, new_voxels;
  };
  struct LinkRow {
    double team_s;
    std::uint64_t sent, received;
  };

  explore::CoverageLogOptions options_;
  mutable std::mutex mutex_;  // everything below (frames on the main thread, stats from any)
  explore::ObservedVoxels observed_;
  std::vector<FrameRow> frames_;
  std::vector<std::uint32_t> voxels_;     // in observation order
  std::vector<std::size_t> first_voxel_;  // per frames_ row: its first entry in voxels_
  std::vector<LinkRow> link_;
  std::vector<Eigen::Vector3f> scratch_;
};

}  // namespace speleo::robot_agent
