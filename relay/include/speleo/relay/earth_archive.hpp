#pragma once
/// @file earth_archive.hpp
/// @brief What the Earth station keeps: every chunk the chain delivered, reassembled into products; GMM
/// products (keyframes: compact form; map summaries: map.sgmm, see product_decoder.hpp) decoded into the
/// rebuilt map. The same class serves the discrete-event run and the real-time Earth station process.
///
/// DIR/earth/: summary.json (bytes and products received, complete, decoded, late), deliveries.csv (one row
/// per chunk, like relay/deliveries.csv), map.json ({"keyframes": [{source_id, product_id, robot_id,
/// robot_sequence, class, map: MAP.json}]}, in (robot_id, robot_sequence, product_id) order); with OG / OM
/// products (missions of `method: og | om`) also the rebuilt baseline map: every complete change set decoded
/// (OG with the mission's voxel edge, OM from its .ot stream) and fused per robot in (robot_id,
/// robot_sequence) order as the mothership fuses them (baselines::ChangeSetFusion), written as
/// baseline_occupied.ply and baseline_occupied_keys.csv (occupied_outputs.hpp).

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/baselines/change_set_fusion.hpp"
#include "speleo/gmm/keyframe.hpp"
#include "speleo/relay/packet.hpp"

namespace speleo::relay {

class EarthArchive {
 public:
  /// @p baseline_resolution: the mission's `baseline: {resolution}` (OG change sets do not carry it).
  explicit EarthArchive(double baseline_resolution = 0.1) : baseline_resolution_(baseline_resolution) {}
  /// Records @p p, delivered at mission time @p t_s.
  void add(const Packet& p, double t_s);
  /// Chunks delivered at or before @p until_s count; later ones are still in transit. Reassembles, decodes
  /// and returns summary.json's content.
  [[nodiscard]] nlohmann::json summary(double until_s) const;
  /// Writes summary.json, deliveries.csv and map.json into @p dir (atomically).
  void write(const std::filesystem::path& dir, double until_s) const;

  struct Decoded {
    std::uint32_t source_id = 0, robot_id = 0;
    std::uint64_t product_id = 0, robot_sequence = 0;
    DataClass data_class = DataClass::kKeyframe;
    gmm::KeyframeGmm keyframe;
  };
  /// Complete GMM products delivered by @p until_s, decoded; @p errors gets one line per product that did
  /// not decode.
  [[nodiscard]] std::vector<Decoded> rebuilt_map(double until_s,
                                                 std::vector<std::string>* errors = nullptr) const;

  /// @brief The baseline map rebuilt from the complete OG / OM products delivered by @p until_s.
  struct Baseline {
    baselines::ChangeSetFusion fusion;
    std::size_t products_decoded = 0;
  };
  /// @p errors gets one line per product that did not decode.
  [[nodiscard]] Baseline rebuilt_baseline(double until_s, std::vector<std::string>* errors = nullptr) const;

 private:
  struct Chunk {
    Packet packet;
    double t_s;
  };
  /// A complete product: its first chunk (header fields) and its reassembled bytes.
  struct Assembled {
    const Packet* first = nullptr;
    std::vector<std::uint8_t> bytes;
  };
  /// Complete products delivered by @p until_s whose class passes @p wanted, in (robot_id, robot_sequence,
  /// product_id) order; a product whose bytes do not add up to its total_bytes goes to @p errors.
  [[nodiscard]] std::vector<Assembled> assembled(double until_s, bool (*wanted)(DataClass),
                                                 std::vector<std::string>* errors) const;
  using ProductKey = std::tuple<std::uint32_t, std::uint64_t>;  // source, product
  std::vector<Chunk> chunks_;
  double baseline_resolution_;
};

}  // namespace speleo::relay
