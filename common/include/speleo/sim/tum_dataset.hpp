#pragma once
/// @file tum_dataset.hpp
/// @brief Dataset folders in the TUM RGB-D layout, written by `speleo-sim fly` and read back the same way
/// as recorded data.
///
/// Layout:
///  - `depth/<timestamp>.png`: 16-bit depth, value / depth_scale = metres (TUM: 5000), 0 = no return;
///  - `depth.txt`: "timestamp filename" lines (comments start with '#');
///  - `groundtruth.txt`: "timestamp tx ty tz qx qy qz qw" lines: the pose of the camera's *optical*
///    frame (z forward, x right, y down) in the world, as in TUM RGB-D;
///  - `camera.yaml`: fx, fy, cx, cy, width, height, depth_scale, min_range, max_range (and, from
///    speleo-sim, the world spec and the fixed body-from-optical rotation). Recorded TUM sequences come
///    without it: pass the intrinsics to the reader instead.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/depth_image.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::sim {

struct StampedPose {
  double timestamp = 0.0;  ///< seconds
  geometry::Pose pose;
};

/// "timestamp tx ty tz qx qy qz qw" per line. @throws io::ReadError naming the file and line.
[[nodiscard]] std::vector<StampedPose> read_tum_trajectory(const std::filesystem::path& path);
/// The text of a trajectory file, with a comment header.
[[nodiscard]] std::string format_tum_trajectory(const std::vector<StampedPose>& poses,
                                                const std::string& comment);

struct TumFrame {
  double timestamp = 0.0;
  std::filesystem::path depth_file;    ///< absolute (the dataset folder joined with the listed name)
  std::optional<geometry::Pose> pose;  ///< optical frame in the world, when groundtruth.txt has one near
};

struct TumDataset {
  std::filesystem::path folder;
  sensors::CameraIntrinsics intrinsics;
  double depth_scale = 5000.0;
  std::vector<TumFrame> frames;

  /// Reads frame @p i's depth image. @throws io::ReadError.
  [[nodiscard]] sensors::DepthImage load_depth(std::size_t i) const;
};

struct TumReadOptions {
  /// Used when the folder has no camera.yaml (recorded TUM data); ignored otherwise.
  std::optional<sensors::CameraIntrinsics> intrinsics;
  double depth_scale = 5000.0;        ///< likewise
  double max_time_difference = 0.02;  ///< s, when pairing depth frames with ground-truth poses
};

/// @throws io::ReadError naming the file and line: no depth.txt, no intrinsics, bad lines, a listed depth
///         file that does not exist.
[[nodiscard]] TumDataset read_tum_dataset(const std::filesystem::path& folder,
                                          const TumReadOptions& options = {});

}  // namespace speleo::sim
