#pragma once
/// @file information_reward.hpp
/// @brief The planner's reward: CSQMI (csqmi.hpp) of the depth sensor's beams over the local occupancy
/// grid, at sensor poses along a primitive, with decimated beams and redundant beams skipped.
///
/// Beams. The camera's pixel grid decimated by `beam_stride` (pixel centres stride/2, 3 stride/2, ...)
/// gives the beam directions; each beam runs from the sensor for `max_range` metres, clipped where it
/// leaves the local grid (space outside the window is not in the map). Its cells are the voxels it
/// crosses (exact voxel traversal), at the distance of the middle of its chord through each, with
/// occupancy probability 1 / (1 + exp(-log_odds)). Voxels at the grid's clamping bounds are saturated
/// (another reading cannot change them), so with `clamped_cells_known` they count as certain (0 or 1):
/// a beam through saturated space carries no information, and a beam stops after a certain hit.
///
/// Redundant beams. Within one evaluation context (a CountedCells set, e.g. one path of the tree), a beam
/// whose uncertain cells were already counted, for at least `redundant_fraction` of them, is skipped
/// (counts 0); otherwise its CSQMI is added and its uncertain cells are counted. This stands in for the
/// beams' mutual dependence, which summing per-beam CSQMI ignores.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/csqmi.hpp"
#include "speleo/planning/motion_primitive.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::planning {

/// The depth sensor as the planner sees it.
struct DepthSensorModel {
  sensors::CameraIntrinsics intrinsics = sensors::CameraIntrinsics::kinect().decimated(2);  ///< 320x240
  int beam_stride = 32;    ///< every stride-th pixel in u and v: 10 x 7 = 70 beams at 320x240
  double max_range = 5.0;  ///< metres along each beam
  /// Rotation from the sensor's optical frame (z forward, x right, y down) to the body (x forward, z up):
  /// the simulator's camera mounting (speleo/sim/depth_camera.hpp).
  Eigen::Matrix3d body_from_optical = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();

  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
  /// Unit beam directions in the optical frame.
  [[nodiscard]] std::vector<Eigen::Vector3d> beam_directions() const;
};

struct InformationOptions {
  double sigma = 0.05;              ///< range noise of the CSQMI measurement model, metres
  double truncation_sigmas = 3.0;   ///< pairs farther apart than this many sqrt(2) sigma dropped; <= 0: none
  bool clamped_cells_known = true;  ///< saturated voxels count as certain (see the file comment)
  double redundant_fraction = 0.5;  ///< skip a beam with this fraction of its cells counted; > 1: never
  double view_dt = 1.0;             ///< seconds between sensor poses along a primitive (the last at its end)
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// @brief A set of voxel indices of one grid, cleared in O(1) (a stamp per voxel, 4 bytes each). Voxels
/// met along beams lie close together in index space, so the stamps they touch stay in cache; an open
/// addressing hash set measured slower here (speleo-plan-bench, 2026-12-14).
class CountedCells {
 public:
  explicit CountedCells(std::size_t grid_size = 0) : stamp_(grid_size, 0) {}
  void clear();
  [[nodiscard]] bool contains(std::uint32_t index) const { return stamp_[index] == generation_; }
  void insert(std::uint32_t index) { stamp_[index] = generation_; }
  [[nodiscard]] std::size_t grid_size() const { return stamp_.size(); }

 private:
  std::vector<std::uint32_t> stamp_;
  std::uint32_t generation_ = 1;
};

/// What the evaluations did (cumulative).
struct InformationStats {
  std::size_t beams_evaluated = 0;
  std::size_t beams_skipped = 0;  ///< redundant
  std::size_t cells = 0;          ///< cells entered into CSQMI sums
};

/// @brief CSQMI of the sensor over one grid. Keeps a reference to the grid, which must outlive it.
/// Probabilities come from a table of the logistic function over the grid's clamping range (1/1024
/// log-odds steps, linear interpolation: error below 1e-7), computed exactly outside it.
class InformationReward {
 public:
  /// @throws std::invalid_argument when the sensor model or options are invalid.
  InformationReward(const occupancy::OccupancyGrid& grid, const DepthSensorModel& sensor = {},
                    const InformationOptions& options = {});

  /// The cells of the beam from @p origin along unit @p direction (see the file comment); probabilities as
  /// used (after saturation), distances ascending; `indices` gets the voxel indices.
  [[nodiscard]] BeamCells beam_cells(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                     std::vector<std::uint32_t>* indices = nullptr) const;
  /// CSQMI of one beam, no redundancy rule.
  [[nodiscard]] double beam(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction);
  /// Sum over the decimated beams at body pose @p body, with the redundancy rule over @p counted; the
  /// voxels newly counted are appended to @p newly (when given).
  [[nodiscard]] double at_pose(const geometry::Pose& body, CountedCells& counted,
                               std::vector<std::uint32_t>* newly = nullptr);
  /// Sum over the sensor poses along @p primitive (every view_dt from the start, excluding the start
  /// itself, and the end).
  [[nodiscard]] double along(const MotionPrimitive& primitive, CountedCells& counted,
                             std::vector<std::uint32_t>* newly = nullptr);
  /// The sensor poses along() uses.
  [[nodiscard]] std::vector<geometry::Pose> view_poses(const MotionPrimitive& primitive) const;

  [[nodiscard]] double probability(std::uint32_t index) const {
    return probability_of(grid_->log_odds(index));
  }
  /// The probability the reward uses for log-odds @p l (saturated values certain when so configured).
  [[nodiscard]] double probability_of(float l) const;
  [[nodiscard]] const InformationStats& stats() const { return stats_; }
  [[nodiscard]] const DepthSensorModel& sensor() const { return sensor_; }
  [[nodiscard]] const InformationOptions& options() const { return options_; }
  [[nodiscard]] std::size_t beam_count() const { return directions_.size(); }

 private:
  /// Fills the scratch cell arrays for a beam; returns the beam's length.
  double trace(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;

  const occupancy::OccupancyGrid* grid_;
  DepthSensorModel sensor_;
  InformationOptions options_;
  std::vector<Eigen::Vector3d> directions_;  // optical frame
  CsqmiBeam csqmi_;
  float table_lo_ = 0.0f, table_hi_ = 0.0f;  // the table's log-odds range
  double table_scale_ = 1024.0;              // entries per unit log-odds
  std::vector<double> table_;                // logistic(table_lo_ + k / table_scale_)
  mutable std::vector<double> p_, d_;
  mutable std::vector<std::uint32_t> idx_;
  std::vector<std::uint32_t> fresh_;
  InformationStats stats_;
};

}  // namespace speleo::planning
