/// @file coverage_recorder.cpp
/// @brief CoverageRecorder: own rays -> observed ground-truth voxels per frame; map bytes at 1 Hz.

#include "speleo/robot_agent/coverage_recorder.hpp"

#include <cstdio>
#include <string>

#include "speleo/io/atomic_file.hpp"

namespace speleo::robot_agent {

CoverageRecorder::CoverageRecorder(const explore::CoverageLogOptions& options)
    : options_(options), observed_(options.lattice) {}

void CoverageRecorder::add_frame(std::size_t frame, double due_team_s, double done_team_s,
                                 const geometry::Pose& optical_in_mission,
                                 const sensors::PointCloud& points) {
  const Eigen::Matrix3d r = optical_in_mission.rotation();
  const Eigen::Vector3d t = optical_in_mission.translation();
  const std::lock_guard lock(mutex_);
  scratch_.clear();
  const auto every = static_cast<std::size_t>(options_.point_stride);
  for (std::size_t i = 0; i < points.size(); i += every)  // as the fast mode: every stride-th valid point
    scratch_.push_back((r * points[i].cast<double>() + t).cast<float>());
  first_voxel_.push_back(voxels_.size());
  const std::size_t fresh = observed_.add_scan(t, scratch_, voxels_);
  frames_.push_back({frame, due_team_s, done_team_s, scratch_.size(), fresh});
}

void CoverageRecorder::add_link_sample(double team_s, std::uint64_t bytes_sent,
                                       std::uint64_t bytes_received) {
  const std::lock_guard lock(mutex_);
  link_.push_back({team_s, bytes_sent, bytes_received});
}

nlohmann::json CoverageRecorder::stats_json() const {
  const std::lock_guard lock(mutex_);
  const explore::CoverageLattice& l = options_.lattice;
  return {{"frames", frames_.size()},
          {"voxels_observed", observed_.observed()},
          {"link_samples", link_.size()},
          {"lattice",
           {{"origin", {l.origin.x(), l.origin.y(), l.origin.z()}},
            {"size", {l.size.x(), l.size.y(), l.size.z()}},
            {"resolution", l.resolution_m}}},
          {"point_stride", options_.point_stride},
          {"files", {"coverage_frames.csv", "observed_voxels.csv", "link_log.csv"}}};
}

void CoverageRecorder::write(const std::filesystem::path& dir) const {
  const std::lock_guard lock(mutex_);
  std::string frames = "frame,due_team_s,done_team_s,rays,new_voxels\n";
  std::string voxels = "frame,index\n";
  char buf[128];
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    const FrameRow& row = frames_[f];
    std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%zu,%zu\n", row.frame, row.due_team_s, row.done_team_s,
                  row.rays, row.new_voxels);
    frames += buf;
    const std::size_t end = f + 1 < frames_.size() ? first_voxel_[f + 1] : voxels_.size();
    for (std::size_t v = first_voxel_[f]; v < end; ++v) {
      std::snprintf(buf, sizeof buf, "%zu,%u\n", row.frame, voxels_[v]);
      voxels += buf;
    }
  }
  std::string link = "team_s,bytes_sent,bytes_received\n";
  for (const LinkRow& row : link_) {
    std::snprintf(buf, sizeof buf, "%.6f,%llu,%llu\n", row.team_s, static_cast<unsigned long long>(row.sent),
                  static_cast<unsigned long long>(row.received));
    link += buf;
  }
  io::write_file_atomic(dir / "coverage_frames.csv", frames);
  io::write_file_atomic(dir / "observed_voxels.csv", voxels);
  io::write_file_atomic(dir / "link_log.csv", link);
}

}  // namespace speleo::robot_agent
