#pragma once
/// @file baseline_receiver.hpp
/// @brief The mothership's side of the baselines (`method: og | om`): every robot's change-set chunks
/// from speleo/og_changes or speleo/octomap_changes (transient-local history, robots found at run time)
/// validated and reassembled (idl::ChangeSetAssembler), fused into one global map (baselines::
/// ChangeSetFusion: each robot's latest values, clamped log-odds sum; mission frame, lattice anchored at
/// 0), counted per robot, and handed on as relay products.
///
/// Exports (export_to, beside the GMM exports): `map.bt` (octomap::OcTree binary stream of the fused
/// map's known voxels at the baseline resolution, written after the GMM exporter so it is the baseline's),
/// `baseline_occupied.ply` and `baseline_occupied_keys.csv` (`map,x,y,z`: the fused map's occupied lattice
/// keys, `fused`, and each robot's own, by id). summary.json gets a "baseline" object (summary_json).
/// Relay products: OG, one DATA_OG_CHANGES product per chunk (each chunk is a complete 8 n + 24-byte
/// change set); OM, one DATA_OCTOMAP_CHANGES product per reassembled change set (the .ot stream).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/baselines/change_set_fusion.hpp"
#include "speleo/baselines/map_method.hpp"
#include "speleo/idl/change_set_message.hpp"
#include "speleo/qos/change_set_reader.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::mothership {

class BaselineReceiver {
 public:
  /// A product for the relay: octomap (else OG), robot, its first chunk's sequence number, payload.
  using ProductSink = std::function<void(bool octomap, std::uint32_t robot_id, std::uint64_t sequence,
                                         std::vector<std::uint8_t> payload)>;

  /// @throws std::invalid_argument for method gmm, std::runtime_error when DDS refuses an entity.
  BaselineReceiver(qos::Participant& participant, baselines::MapMethod method, double resolution,
                   ProductSink sink);
  ~BaselineReceiver();
  BaselineReceiver(const BaselineReceiver&) = delete;
  BaselineReceiver& operator=(const BaselineReceiver&) = delete;

  /// Writes map.bt, baseline_occupied.ply and baseline_occupied_keys.csv into @p dir, each atomically.
  void export_to(const std::filesystem::path& dir) const;
  /// summary.json's "baseline" object.
  [[nodiscard]] nlohmann::json summary_json() const;

 private:
  template <typename Msg>
  void on_chunk(const Msg& chunk);

  baselines::MapMethod method_;
  double resolution_;
  ProductSink sink_;
  mutable std::mutex mutex_;
  idl::ChangeSetAssembler assembler_;
  baselines::ChangeSetFusion fusion_;
  std::map<std::string, std::uint64_t> rejected_by_reason_;
  std::map<std::uint32_t, std::uint64_t> chunks_by_robot_;
  std::map<std::uint32_t, std::vector<std::uint8_t>> om_bytes_;
  std::uint64_t version_ = 1;                   // bumped by every apply
  mutable std::uint64_t exported_version_ = 0;  // version_ at the last export_to
  mutable std::uint64_t exports_ = 0;
  mutable std::size_t fused_occupied_ =
      0;  // occupied voxels of the fused map at that export  // OM: the change set being reassembled
  std::unique_ptr<qos::ChangeSetReader> reader_;  // last: destroyed first
};

}  // namespace speleo::mothership
