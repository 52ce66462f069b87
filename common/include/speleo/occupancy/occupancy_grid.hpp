#pragma once
/// @file occupancy_grid.hpp
/// @brief A dense, robot-centred (rolling) 3-D log-odds occupancy grid with OctoMap's update semantics.
///
/// The grid is a window of dims[0] x dims[1] x dims[2] voxels on a Lattice; cell (0, 0, 0) is lattice
/// voxel offset(). Values are float log-odds, 0 meaning unknown (never observed). Updates follow
/// octomap::OcTree: l += hit or miss, then clamp to [clamp_min, clamp_max]; a voxel is occupied when
/// l >= logit(occupied_threshold), as OcTree::isNodeOccupied.
///
/// Batch semantics (insert_points), as octomap::OccupancyOcTreeBase::insertPointCloud with
/// discretize = false: over the whole batch the set of voxels traversed by some ray (free) and the set of
/// end voxels (occupied) are formed, voxels in both are removed from the free set, and then every free
/// voxel gets exactly one miss and every occupied voxel exactly one hit, however many rays touched it.
/// A ray's own end voxel is never in its traversed set, and the origin's voxel is (unless the end lies in
/// it). Points farther than max_range from the origin are truncated to max_range along their ray and give
/// no hit; the truncated end's voxel is not updated (as OctoMap). Rays are clipped to the grid: only
/// voxels inside the window are updated.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/detail/batched_walk.hpp"
#include "speleo/occupancy/ray_traversal.hpp"

namespace speleo::occupancy {

/// Grid dimensions in voxels (x, y, z).
using GridDims = std::array<std::uint32_t, 3>;

/// @brief The grid's shape, lattice and sensor model. Defaults are octomap::OcTree's.
struct OccupancyGridOptions {
  double resolution = 0.1;         ///< voxel edge, metres
  GridDims dims = {128, 128, 64};  ///< voxels per axis; the product must fit a uint32 index
  /// A point on the voxel lattice: boundaries lie at anchor + k * resolution. (0, 0, 0) gives OctoMap's
  /// voxel boundaries (and keys) at the same resolution.
  Eigen::Vector3d lattice_anchor = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< initial centre (see OccupancyGrid::recentre)
  double prob_hit = 0.7;                             ///< OcTree default; log-odds logit(0.7) = 0.847
  double prob_miss = 0.4;                            ///< log-odds -0.405
  double clamp_min = 0.1192;                         ///< log-odds -2.000
  double clamp_max = 0.971;                          ///< log-odds 3.511
  double occupied_threshold = 0.5;                   ///< occupied when p >= this (log-odds 0)
  double free_threshold = 0.5;                       ///< free when p < this; between the two: unknown

  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Per-call ray options.
struct InsertOptions {
  /// Points farther than this from the origin are truncated to it and give no hit; < 0: no limit
  /// (OctoMap's maxrange = -1).
  double max_range = -1.0;
  /// @throws std::invalid_argument naming the bad field (NaN, or 0).
  void validate() const;
};

/// What one insert did.
struct InsertStats {
  std::size_t rays = 0;              ///< rays traced
  std::size_t rays_truncated = 0;    ///< beyond max_range: no hit
  std::size_t rays_rejected = 0;     ///< non-finite or beyond the lattice's key range: ignored
  std::size_t occupied_updates = 0;  ///< voxels given one hit
  std::size_t free_updates = 0;      ///< voxels given one miss
  InsertStats& operator+=(const InsertStats& o);
};

enum class Occupancy : std::uint8_t { unknown, free, occupied };

/// One recorded cell: linear index in the grid window and its log-odds.
struct CellChange {
  std::uint32_t index = 0;
  float log_odds = 0.0f;
  friend bool operator==(const CellChange&, const CellChange&) = default;
};

/// @brief The voxels whose value changed since OccupancyGrid::mark_changes, with the window they are
/// indexed in. With the grid's static lattice and dims, offset (3 x int32) and the cells are what a receiver
/// needs to replay the change exactly (the OG baseline's 8 N + 24 byte form).
struct ChangeSet {
  double resolution = 0.0;
  Eigen::Vector3d lattice_anchor = Eigen::Vector3d::Zero();
  GridDims dims = {0, 0, 0};
  VoxelKey offset = VoxelKey::Zero();  ///< lattice key of cell (0, 0, 0) when the set was taken
  std::vector<CellChange> cells;       ///< ascending index, current values
};

/// @brief Dense float log-odds grid on a lattice window; see the file comment for the update semantics.
class OccupancyGrid {
 public:
  /// @throws std::invalid_argument when the options are invalid.
  explicit OccupancyGrid(const OccupancyGridOptions& options = {});

  // Geometry ---------------------------------------------------------------------------------------------
  [[nodiscard]] const OccupancyGridOptions& options() const { return options_; }
  [[nodiscard]] const Lattice& lattice() const { return lattice_; }
  [[nodiscard]] double resolution() const { return lattice_.resolution(); }
  [[nodiscard]] const GridDims& dims() const { return dims_; }
  [[nodiscard]] std::size_t size() const { return values_.size(); }
  /// Lattice key of cell (0, 0, 0).
  [[nodiscard]] const VoxelKey& offset() const { return offset_; }
  /// Lower corner of cell (0, 0, 0), metres.
  [[nodiscard]] Eigen::Vector3d origin() const { return lattice_.corner(offset_); }
  /// Upper corner of the last cell, metres.
  [[nodiscard]] Eigen::Vector3d max_corner() const;
  /// Centre of the window, metres.
  [[nodiscard]] Eigen::Vector3d centre() const { return 0.5 * (origin() + max_corner()); }

  /// Linear index of cell (x, y, z) (x fastest). No bounds check.
  [[nodiscard]] std::uint32_t index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    return x + dims_[0] * (y + dims_[1] * z);
  }
  /// Cell coordinates of a linear index.
  [[nodiscard]] std::array<std::uint32_t, 3> cell(std::uint32_t index) const;
  /// Lattice key of a linear index.
  [[nodiscard]] VoxelKey key(std::uint32_t index) const;
  /// Linear index of a lattice key, or nothing when outside the window.
  [[nodiscard]] std::optional<std::uint32_t> index_of_key(const VoxelKey& key) const;
  /// Linear index of the voxel holding @p p, or nothing when outside the window or not finite.
  [[nodiscard]] std::optional<std::uint32_t> index_of(const Eigen::Vector3d& p) const;
  [[nodiscard]] Eigen::Vector3d voxel_centre(std::uint32_t index) const {
    return lattice_.centre(key(index));
  }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p) const { return index_of(p).has_value(); }

  // Values -----------------------------------------------------------------------------------------------
  [[nodiscard]] float log_odds(std::uint32_t index) const { return values_[index]; }
  [[nodiscard]] std::span<const float> values() const { return values_; }
  /// Sets a value (recorded as a change); no clamping.
  void set_log_odds(std::uint32_t index, float value);
  [[nodiscard]] Occupancy classify(float log_odds) const;
  [[nodiscard]] Occupancy occupancy(std::uint32_t index) const { return classify(values_[index]); }
  /// Voxels of each class (unknown, free, occupied).
  [[nodiscard]] std::array<std::size_t, 3> counts() const;
  /// Everything unknown again (recorded as changes).
  void clear();

  [[nodiscard]] float hit_log_odds() const { return hit_; }
  [[nodiscard]] float miss_log_odds() const { return miss_; }
  [[nodiscard]] float clamp_min_log_odds() const { return clamp_min_; }
  [[nodiscard]] float clamp_max_log_odds() const { return clamp_max_; }
  [[nodiscard]] float occupied_log_odds() const { return occupied_; }
  [[nodiscard]] float free_log_odds() const { return free_; }

  // Rolling window ---------------------------------------------------------------------------------------
  /// Moves the window so that @p centre falls in cell dims / 2 (snapped to whole voxels): contents keep
  /// their world place, cells leaving are dropped, cells entering are unknown. Returns the shift in voxels.
  VoxelKey recentre(const Eigen::Vector3d& centre);
  /// Moves the window by @p cells voxels (offset += cells), as recentre does.
  void shift(const VoxelKey& cells);
  /// Moves the window so that cell (0, 0, 0) is lattice key @p offset.
  void move_to(const VoxelKey& offset) { shift(offset - offset_); }

  // Ray insertion ----------------------------------------------------------------------------------------
  /// One ray as a batch of one.
  InsertStats insert_ray(const Eigen::Vector3f& origin, const Eigen::Vector3f& end,
                         const InsertOptions& options = {});
  /// One batch (a scan): OctoMap insertPointCloud semantics, see the file comment.
  InsertStats insert_points(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points,
                            const InsertOptions& options = {});

  // Change sets ------------------------------------------------------------------------------------------
  /// Starts recording changes afresh (the first call turns recording on).
  void mark_changes();
  /// Stops recording and frees the record.
  void stop_recording_changes();
  [[nodiscard]] bool recording_changes() const { return !changed_flag_.empty(); }
  /// Cells written with a new value since the mark (indices in the current window; a recentre re-indexes
  /// them and drops those that left), with their current values.
  [[nodiscard]] ChangeSet changes() const;
  [[nodiscard]] std::size_t changed_count() const { return changed_.size(); }
  /// Replays a change set: moves the window to its offset, then sets each cell's value.
  /// @throws std::invalid_argument when resolution, anchor or dims differ, or an index is out of range.
  void apply_changes(const ChangeSet& changes);

  /// Which walk kernel insert_points uses (tests compare them; results are identical).
  void set_walk_kernel(detail::WalkKernel kernel) { kernel_ = kernel; }

 private:
  enum Mark : std::uint8_t { kNone = 0, kFree = 1, kHit = 2 };
  /// A batch from an origin in the window: rays whose end's 3x3x3 lies in the window are set up for the
  /// batched walk, the others traced with clipping. Records the hits.
  void insert_from_inside(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points,
                          const InsertOptions& options, InsertStats& stats);
  /// A batch from an origin outside the window: every ray traced with clipping. Records the hits.
  void insert_from_outside(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points,
                           const InsertOptions& options, InsertStats& stats);
  /// A batch from an origin in the window, as insert_from_inside goes through it.
  struct InsideBatch {
    Eigen::Vector3f origin;
    double max_range = -1.0;
    std::uint32_t origin_cell[3];
    detail::OriginTerms terms;
    detail::StageGeometry geometry;
    std::array<std::uint32_t, 3> lo{}, hi{};  // box of the staged rays' end cells; lo > hi: none
  };
  /// One point of such a batch: staged for the batched walk, or traced with clipping. Records its hit.
  void stage_point(const Eigen::Vector3f& p, InsideBatch& batch, InsertStats& stats);
  /// The leading simple points (detail::stage_simple_points), as far as the stage has room; returns how many.
  std::size_t stage_simple(const Eigen::Vector3f* points, std::size_t count, InsideBatch& batch,
                           InsertStats& stats);
  /// Lattice keys of @p p; false when one lies beyond +-kMaxLatticeKey.
  bool keys_in_range(const Eigen::Vector3f& p, std::int32_t key[3]) const;
  /// Marks the voxels the ray traverses (not its end) inside the window.
  void trace_clipped(const Eigen::Vector3f& origin, const Eigen::Vector3f& end);
  /// detail::setup_ray's origin terms for the batch's origin; sets @p ol to the origin's cell.
  [[nodiscard]] detail::OriginTerms origin_terms(const Eigen::Vector3f& origin, std::uint32_t ol[3]) const;
  /// Sets up and walks the staged rays (detail::prepare_rays, walk_rays in order of length).
  void walk_staged(const detail::OriginTerms& origin);
  void extend_box(std::uint32_t x, std::uint32_t y, std::uint32_t z);
  void commit_batch(InsertStats& stats);
  void record(std::uint32_t index) {
    if (!changed_flag_.empty() && !changed_flag_[index]) {
      changed_flag_[index] = 1;
      changed_.push_back(index);
    }
  }

  OccupancyGridOptions options_;
  Lattice lattice_;
  GridDims dims_;
  VoxelKey offset_ = VoxelKey::Zero();
  Eigen::Vector3d box_min_, box_max_;  // window bounds, metres (refreshed on shift)
  float hit_, miss_, clamp_min_, clamp_max_, occupied_, free_;
  std::vector<float> values_;
  std::vector<std::uint8_t> batch_mark_;  // all kNone between batches; one scratch byte past the window
  // Rays from an origin in the window, staged for walk_staged: end - origin per axis (kStage floats each),
  // end index, Manhattan key distance origin -> end.
  static constexpr std::size_t kStage = 512;
  std::vector<float> stage_d_ = std::vector<float>(3 * kStage);
  std::vector<std::uint32_t> stage_end_ = std::vector<std::uint32_t>(kStage);
  std::vector<std::uint32_t> stage_steps_ = std::vector<std::uint32_t>(kStage);
  std::size_t staged_ = 0;
  std::vector<detail::PreparedRay> prepared_;
  std::vector<std::uint32_t> walk_order_;
  std::vector<std::uint32_t> batch_hits_;
  std::array<std::uint32_t, 3> box_lo_{}, box_hi_{};  // cells a batch marked lie in [lo, hi]; lo > hi: none
  detail::WalkKernel kernel_ = detail::WalkKernel::automatic;
  std::vector<std::uint8_t> changed_flag_;  // empty: not recording
  std::vector<std::uint32_t> changed_;
};

/// logit(p) in float, as octomap::logodds.
[[nodiscard]] float logodds(double probability);

}  // namespace speleo::occupancy
