#pragma once
/// @file octomap_baseline.hpp
/// @brief The OctoMap (OM) baseline (§3.1): an octomap::OcTree updated with insertPointCloud from the raw
/// points, whose change set is the full probabilistic model serialised as a `.ot` stream
/// (AbstractOcTree::write: a text header, then every node's float log-odds and child bitmask, depth first).
/// OctoMap's headers stay inside this module's sources.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "speleo/baselines/fidelity.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"

namespace speleo::baselines {

/// @brief The OcTree's sensor model and resolution. Defaults are octomap::OcTree's.
struct OctoMapOptions {
  double resolution = 0.1;
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  double occupied_threshold = 0.5;
  double max_range = -1.0;  ///< insertPointCloud's maxrange (< 0: none)
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// One leaf of the tree: its OctoMap key (finest level), depth (16 = finest voxel) and log-odds.
struct OctoMapLeaf {
  std::array<std::uint16_t, 3> key{};
  unsigned depth = 0;
  float log_odds = 0.0f;
  friend bool operator==(const OctoMapLeaf&, const OctoMapLeaf&) = default;
};

struct OctoMapDecodeResult;

/// @brief An OcTree (owned behind a pointer so that OctoMap stays out of this header).
class OctoMapModel {
 public:
  /// @throws std::invalid_argument on bad options.
  explicit OctoMapModel(const OctoMapOptions& options = {});
  ~OctoMapModel();
  OctoMapModel(OctoMapModel&&) noexcept;
  OctoMapModel& operator=(OctoMapModel&&) noexcept;

  /// One scan: OcTree::insertPointCloud(points, origin, max_range) (discretize = false, lazy_eval = false).
  void insert_scan(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> points);

  [[nodiscard]] double resolution() const;
  [[nodiscard]] std::size_t node_count() const;
  [[nodiscard]] std::size_t leaf_count() const;
  /// Every leaf, in the tree's depth-first order.
  [[nodiscard]] std::vector<OctoMapLeaf> leaves() const;
  /// Finest-level voxels the tree calls occupied (isNodeOccupied), in Speleo lattice keys (OctoMap key
  /// minus 2^15, anchor 0); a coarser occupied leaf contributes every voxel it covers.
  [[nodiscard]] VoxelSet occupied_voxels() const;

  /// Sets each finest-level voxel (Speleo lattice key, anchor 0) to its log-odds (OcTree::setNodeValue,
  /// lazily), then updates the inner nodes and prunes as OctoMap does. Builds a change set's tree (a fresh
  /// model given one batch's changed voxels) or applies a decoded one. Returns the voxels refused: keys
  /// outside OctoMap's range (|key| >= 2^15) or non-finite values.
  [[nodiscard]] std::size_t set_voxels(std::span<const occupancy::KeyedLogOdds> voxels);
  /// Every finest-level voxel the tree holds with its value (a coarser leaf gives every voxel it covers),
  /// in key_less order.
  [[nodiscard]] std::vector<occupancy::KeyedLogOdds> voxel_values() const;
  /// The full probabilistic model as OcTree::write produces it (the `.ot` file's bytes).
  [[nodiscard]] std::vector<std::uint8_t> serialise() const;

 private:
  friend OctoMapDecodeResult decode_octomap(std::span<const std::uint8_t> bytes);
  struct Impl;
  struct FromImpl {};
  OctoMapModel(FromImpl, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// @brief Size of the `.ot` stream (OcTree::write) of a tree holding exactly @p voxels (finest-level
/// voxels, Speleo lattice keys, anchor 0) pruned as OctoMap prunes (8 leaf children of equal value become
/// one leaf), computed without building the tree: the header OcTree::write prints (taken once from a real
/// one-voxel tree at this resolution) plus 5 bytes per node. Equals the serialise().size() of a fresh
/// OctoMapModel given set_voxels(voxels) (tested); a mission's per-frame change sets are sized this way
/// because building millions of OcTree nodes per frame is what made the OM baseline slow.
/// @throws std::invalid_argument for a key outside OctoMap's range (|key| >= 2^15) or duplicate keys.
[[nodiscard]] std::size_t octomap_stream_bytes(std::span<const occupancy::KeyedLogOdds> voxels,
                                               double resolution);

/// @brief Outcome of decoding untrusted `.ot` bytes.
struct OctoMapDecodeResult {
  std::optional<OctoMapModel> value;
  std::string error;
  [[nodiscard]] bool ok() const { return value.has_value(); }
  [[nodiscard]] explicit operator bool() const { return ok(); }
};

/// @brief Decodes a `.ot` stream of an OcTree. The bytes are first checked without OctoMap (header lines
/// "# Octomap OcTree file", `id OcTree`, `size N`, `res R`, `data`; then a node walk that never reads past
/// the end, at most 16 levels below the root, finite log-odds, N nodes, no trailing bytes), and only then
/// handed to AbstractOcTree::read. Never throws on bad bytes.
[[nodiscard]] OctoMapDecodeResult decode_octomap(std::span<const std::uint8_t> bytes);

}  // namespace speleo::baselines
