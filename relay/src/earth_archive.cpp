/// @file earth_archive.cpp
/// @brief Reassembly, decoding and the Earth station's outputs.

#include "speleo/relay/earth_archive.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "speleo/baselines/occupied_outputs.hpp"
#include "speleo/baselines/octomap_baseline.hpp"
#include "speleo/baselines/og_codec.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/relay/product_decoder.hpp"

namespace speleo::relay {
namespace {

bool is_gmm(DataClass c) {
  return c == DataClass::kKeyframe || c == DataClass::kMapSummary;
}

bool is_baseline(DataClass c) {
  return c == DataClass::kOgChanges || c == DataClass::kOctomapChanges;
}

struct Assembly {
  const Packet* first = nullptr;
  std::map<std::uint32_t, const Packet*> chunks;  // by index; a duplicate index keeps the first
  double last_t = 0.0;
  bool late = false;
};

}  // namespace

void EarthArchive::add(const Packet& p, double t_s) {
  chunks_.push_back(Chunk{p, t_s});
}

std::vector<EarthArchive::Assembled> EarthArchive::assembled(double until_s, bool (*wanted)(DataClass),
                                                             std::vector<std::string>* errors) const {
  std::map<ProductKey, Assembly> products;
  for (const Chunk& c : chunks_) {
    if (c.t_s > until_s || !wanted(c.packet.data_class)) continue;
    Assembly& a = products[{c.packet.source_id, c.packet.product_id}];
    if (!a.first) a.first = &c.packet;
    a.chunks.emplace(c.packet.chunk_index, &c.packet);
  }
  std::vector<Assembled> out;
  for (const auto& [key, a] : products) {
    if (a.chunks.size() != a.first->chunk_count) continue;
    Assembled product{a.first, {}};
    for (const auto& [i, p] : a.chunks)
      product.bytes.insert(product.bytes.end(), p->payload.begin(), p->payload.end());
    if (product.bytes.size() != a.first->total_bytes) {
      if (errors)
        errors->push_back("product " + std::to_string(a.first->product_id) + ": " +
                          std::to_string(product.bytes.size()) + " bytes, expected " +
                          std::to_string(a.first->total_bytes));
      continue;
    }
    out.push_back(std::move(product));
  }
  std::sort(out.begin(), out.end(), [](const Assembled& x, const Assembled& y) {
    return std::tie(x.first->robot_id, x.first->robot_sequence, x.first->product_id) <
           std::tie(y.first->robot_id, y.first->robot_sequence, y.first->product_id);
  });
  return out;
}

std::vector<EarthArchive::Decoded> EarthArchive::rebuilt_map(double until_s,
                                                             std::vector<std::string>* errors) const {
  std::vector<Decoded> out;
  for (Assembled& a : assembled(until_s, is_gmm, errors)) {
    ProductDecodeResult r = decode_gmm_product(a.first->data_class, a.bytes);
    if (!r) {
      if (errors) errors->push_back("product " + std::to_string(a.first->product_id) + ": " + r.error);
      continue;
    }
    out.push_back(Decoded{a.first->source_id, a.first->robot_id, a.first->product_id, a.first->robot_sequence,
                          a.first->data_class, std::move(*r.value)});
  }
  return out;
}

EarthArchive::Baseline EarthArchive::rebuilt_baseline(double until_s,
                                                      std::vector<std::string>* errors) const {
  Baseline out;
  for (const Assembled& a : assembled(until_s, is_baseline, errors)) {
    std::string error;
    std::vector<occupancy::KeyedLogOdds> voxels;
    if (a.first->data_class == DataClass::kOgChanges) {
      baselines::OgWireConfig config;
      config.resolution = baseline_resolution_;
      const baselines::OgDecodeResult d = baselines::decode_og_change_set(a.bytes, config);
      if (d) voxels = baselines::keyed_voxels(*d.value);
      error = d.error;
    } else {
      const baselines::OctoMapDecodeResult d = baselines::decode_octomap(a.bytes);
      if (d && std::abs(d.value->resolution() - baseline_resolution_) > 1e-9 * baseline_resolution_)
        error = ".ot resolution " + std::to_string(d.value->resolution()) + " m is not the mission's";
      else if (d)
        voxels = d.value->voxel_values();
      else
        error = d.error;
    }
    if (!error.empty()) {
      if (errors) errors->push_back("product " + std::to_string(a.first->product_id) + ": " + error);
      continue;
    }
    (void)out.fusion.apply(a.first->robot_id, voxels);
    ++out.products_decoded;
  }
  return out;
}

nlohmann::json EarthArchive::summary(double until_s) const {
  std::uint64_t bytes = 0, in_transit = 0, late = 0, packets = 0;
  std::map<ProductKey, std::pair<std::uint32_t, std::set<std::uint32_t>>> seen;
  for (const Chunk& c : chunks_) {
    if (c.t_s > until_s) {
      in_transit += c.packet.payload_bytes;
      continue;
    }
    bytes += c.packet.payload_bytes;
    ++packets;
    if (c.t_s > c.packet.deadline_s) ++late;
    auto& s = seen[{c.packet.source_id, c.packet.product_id}];
    s.first = c.packet.chunk_count;
    s.second.insert(c.packet.chunk_index);
  }
  std::uint64_t complete = 0;
  for (const auto& [k, s] : seen) complete += s.second.size() == s.first ? 1 : 0;
  std::vector<std::string> errors;
  const auto map = rebuilt_map(until_s, &errors);
  const Baseline baseline = rebuilt_baseline(until_s, &errors);
  return {{"until_s", until_s},
          {"bytes_received", bytes},
          {"bytes_in_transit", in_transit},
          {"packets_received", packets},
          {"products_seen", seen.size()},
          {"products_complete", complete},
          {"gmm_products_decoded", map.size()},
          {"baseline_products_decoded", baseline.products_decoded},
          {"baseline_fused_occupied", baseline.fusion.occupied().size()},
          {"decode_errors", errors},
          {"deadline_misses", late}};
}

void EarthArchive::write(const std::filesystem::path& dir, double until_s) const {
  std::filesystem::create_directories(dir);
  io::write_file_atomic(dir / "summary.json", summary(until_s).dump(2) + "\n");
  std::ostringstream del;
  del.precision(12);
  del << "uid,product_id,chunk_index,class,bytes,t_s,late\n";
  for (const Chunk& c : chunks_) {
    if (c.t_s > until_s) continue;
    del << c.packet.uid << ',' << c.packet.product_id << ',' << c.packet.chunk_index << ','
        << to_string(c.packet.data_class) << ',' << c.packet.payload_bytes << ',' << c.t_s << ','
        << (c.t_s > c.packet.deadline_s ? 1 : 0) << '\n';
  }
  io::write_file_atomic(dir / "deliveries.csv", del.str());
  nlohmann::json kfs = nlohmann::json::array();
  for (const Decoded& d : rebuilt_map(until_s)) {
    kfs.push_back({{"source_id", d.source_id},
                   {"product_id", d.product_id},
                   {"robot_id", d.robot_id},
                   {"robot_sequence", d.robot_sequence},
                   {"class", to_string(d.data_class)},
                   {"map", nlohmann::json::parse(io::to_map_json(d.keyframe))}});
  }
  io::write_file_atomic(dir / "map.json", nlohmann::json{{"keyframes", kfs}}.dump() + "\n");
  const Baseline baseline = rebuilt_baseline(until_s);
  if (baseline.products_decoded > 0)
    (void)baselines::write_occupied_outputs(baseline.fusion, baseline_resolution_, dir);
}

}  // namespace speleo::relay
