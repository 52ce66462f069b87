#pragma once
/// @file change_set_message.hpp
/// @brief The baselines' change sets as IDL messages: a batch of changed voxels -> chunked
/// speleo::OgChangeSet / speleo::OctomapChangeSet samples (each under one 64 KB datagram), and received,
/// untrusted chunks -> validated voxels, reassembled per robot.
///
/// Frame: every robot publishes its baseline change sets in the *mission frame* on the lattice anchored
/// at 0 (it knows its start transform), so a receiver applies a peer's voxels without re-keying and the
/// mothership fuses them as they come. (The GMM keyframes stay in each robot's map frame, eq. 1.)
///
/// OG: a change set's window is the bounding box of its changed voxels; every chunk carries the same
/// window (origin, size) and up to MAX_OG_CELLS cells, so each chunk is on its own a valid 8 n + 24-byte
/// change set (og_codec.hpp) and is decoded and applied as it arrives. OM: the .ot stream of an OcTree
/// holding exactly the changed voxels (octomap_baseline.hpp), split into MAX_OCTOMAP_CHUNK_BYTES chunks,
/// decoded once every chunk is in. Chunks of one change set carry consecutive sequence numbers and
/// chunk_index 0 .. chunk_count - 1 (the topics are reliable and ordered per writer).

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "speleo/idl/speleo.h"
#include "speleo/occupancy/sparse_occupancy_map.hpp"

namespace speleo::idl {

/// @brief The messages of one OG change set. @p changes in key_less order (as SparseOccupancyMap gives
/// them), keys in the mission lattice (anchor 0). Empty input gives no message.
/// @throws std::invalid_argument when the window's voxel count does not fit a uint32.
[[nodiscard]] std::vector<speleo::OgChangeSet> og_change_set_messages(
    std::uint32_t robot_id, std::uint64_t first_sequence, std::span<const occupancy::KeyedLogOdds> changes,
    double resolution);

/// @brief The messages of one OM change set (the .ot stream of an OcTree holding exactly @p changes).
/// Also returns the stream's size through @p stream_bytes when given.
[[nodiscard]] std::vector<speleo::OctomapChangeSet> octomap_change_set_messages(
    std::uint32_t robot_id, std::uint64_t first_sequence, std::span<const occupancy::KeyedLogOdds> changes,
    double resolution, std::size_t* stream_bytes = nullptr);

/// One OG chunk as og_codec bytes (its window header and its cells): a complete change set on its own.
[[nodiscard]] std::vector<std::uint8_t> og_chunk_bytes(const speleo::OgChangeSet& chunk);

/// The bytes a chunk counts for: OG 8 n + 24 (the paper's form), OM its .ot bytes.
[[nodiscard]] std::size_t payload_bytes(const speleo::OgChangeSet& chunk);
[[nodiscard]] std::size_t payload_bytes(const speleo::OctomapChangeSet& chunk);

/// @brief What one received chunk gave.
struct ChunkOutcome {
  std::vector<occupancy::KeyedLogOdds> voxels;  ///< to apply now (validated), mission lattice keys
  bool accepted = false;                        ///< the chunk was valid and in order
  bool set_complete = false;                    ///< it was its change set's last chunk
  std::string error;                            ///< why it was refused (empty when accepted)
};

/// @brief Counters of a ChangeSetAssembler.
struct AssemblerStats {
  std::uint64_t chunks_received = 0;
  std::uint64_t chunks_rejected = 0;
  std::uint64_t sets_completed = 0;
  std::uint64_t sets_dropped = 0;  ///< a set left incomplete (a chunk missing or refused)
  std::uint64_t bytes = 0;         ///< payload_bytes of accepted chunks
  std::map<std::uint32_t, std::uint64_t> sets_completed_by_robot;
  std::map<std::uint32_t, std::uint64_t> bytes_by_robot;
};

/// @brief Validates and reassembles one receiver's chunks from every robot. Not thread-safe.
class ChangeSetAssembler {
 public:
  /// @p resolution: the mission's baseline voxel edge; chunks of another resolution are refused.
  explicit ChangeSetAssembler(double resolution);

  [[nodiscard]] ChunkOutcome accept(const speleo::OgChangeSet& chunk);
  [[nodiscard]] ChunkOutcome accept(const speleo::OctomapChangeSet& chunk);
  [[nodiscard]] const AssemblerStats& stats() const { return stats_; }

 private:
  struct Partial {
    bool open = false;
    std::uint32_t next_index = 0;
    std::uint32_t count = 0;
    std::uint64_t next_sequence = 0;
    std::vector<std::uint8_t> bytes;  // OM only
  };
  /// Order check shared by both kinds; opens, advances or drops @p p. Returns an error or "".
  [[nodiscard]] std::string advance(Partial& p, std::uint64_t sequence, std::uint32_t index,
                                    std::uint32_t count);
  [[nodiscard]] ChunkOutcome refuse(Partial& p, std::string error);

  double resolution_;
  std::map<std::uint32_t, Partial> og_, om_;
  AssemblerStats stats_;
};

}  // namespace speleo::idl
