#pragma once
/// @file exporter.hpp
/// @brief Writes the export folder (mothership/README.md describes every file): map.json, map.sgmm,
/// map.ply, map.bt, robots.csv, trajectories.csv, summary.json, each atomically (temp file, fsync, rename),
/// summary.json last, all from one snapshot.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/mothership/fusion_core.hpp"
#include "speleo/mothership/mothership_options.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::mothership {

/// @brief One trajectory sample, mission frame.
struct TrajectoryPoint {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
};

/// @brief What the service adds to the core's snapshot.
struct ServiceState {
  std::map<std::uint32_t, std::uint64_t> deadline_misses;  ///< odometry deadlines missed, per robot
  std::map<std::uint32_t, std::vector<TrajectoryPoint>> trajectories;
  nlohmann::json extra = nlohmann::json::object();  ///< merged into summary.json (products, dds, ...)
};

/// Binary PLY of @p points (float x y z, uchar red green blue, int robot), colour by robot.
[[nodiscard]] std::string encode_robot_ply(const SampledPoints& points);
/// The colour of robot @p id (a fixed palette, by id).
[[nodiscard]] std::array<std::uint8_t, 3> robot_colour(std::uint32_t id);
/// octomap::OcTree binary stream (.bt) of @p grid's known voxels at its resolution.
[[nodiscard]] std::string encode_octomap_bt(const occupancy::OccupancyGrid& grid);

class Exporter {
 public:
  explicit Exporter(const MothershipOptions& options);

  /// Writes every file from @p core and @p state; @p t_s is seconds since the service started.
  /// @throws std::runtime_error naming the file when a write fails.
  void write_all(const CoreSnapshot& core, const ServiceState& state, double t_s, std::uint64_t stamp_ns);
  /// summary.json's content (also used by tests).
  [[nodiscard]] nlohmann::json summary(const CoreSnapshot& core, const ServiceState& state,
                                       std::uint64_t stamp_ns) const;
  [[nodiscard]] std::uint64_t exports_written() const { return exports_; }

 private:
  [[nodiscard]] std::filesystem::path file(const char* name) const { return options_.output_dir / name; }
  void write_robots_csv(const CoreSnapshot& core, const ServiceState& state, double t_s);

  MothershipOptions options_;
  std::string robots_csv_rows_;
  std::map<std::uint32_t, std::pair<double, std::uint64_t>> last_bytes_;  ///< robot -> (t_s, bytes)
  std::uint64_t exports_ = 0;
};

/// Rebuilds the map from `options.output_dir/journal.sgj` exactly as a restarted service does and writes one
/// export from it into output_dir, without DDS (speleo-mothership --replay-export): the map files of an
/// export depend only on the journal's records, so an export of a journal prefix equals, byte for byte, the
/// service's export taken when its journal was that long. Returns the exported snapshot.
/// @throws std::runtime_error naming the file when the journal cannot be read or a file cannot be written.
CoreSnapshot export_from_journal(const MothershipOptions& options, std::uint64_t stamp_ns);

}  // namespace speleo::mothership
