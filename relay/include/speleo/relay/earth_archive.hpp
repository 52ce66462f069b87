#pragma once
/// @file earth_archive.hpp
/// @brief What the Earth station keeps: every chunk the chain delivered, reassembled into products; GMM
/// products (keyframes: compact form; map summaries: map.sgmm, see product_decoder.hpp) decoded into the
/// rebuilt map. The same class serves the discrete-event run and the real-time Earth station process.
///
/// DIR/earth/: summary.json (bytes and products received, complete, decoded, late), deliveries.csv (one row
/// per chunk, like relay/deliveries.csv), map.json ({"keyframes": [{source_id, product_id, robot_id,
/// robot_sequence, class, map: MAP.json}]}, in (robot_id, robot_sequence, product_id) order).

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/relay/packet.hpp"

namespace speleo::relay {

class EarthArchive {
 public:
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

 private:
  struct Chunk {
    Packet packet;
    double t_s;
  };
  using ProductKey = std::tuple<std::uint32_t, std::uint64_t>;  // source, product
  std::vector<Chunk> chunks_;
};

}  // namespace speleo::relay
