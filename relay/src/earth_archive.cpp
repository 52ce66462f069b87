/// @file earth_archive.cpp
/// @brief Reassembly, decoding and the Earth station's outputs.

#include "speleo/relay/earth_archive.hpp"

#include <algorithm>
#include <set>
#include <sstream>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/relay/product_decoder.hpp"

namespace speleo::relay {
namespace {

bool is_gmm(DataClass c) {
  return c == DataClass::kKeyframe || c == DataClass::kMapSummary;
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

std::vector<EarthArchive::Decoded> EarthArchive::rebuilt_map(double until_s,
                                                             std::vector<std::string>* errors) const {
  std::map<ProductKey, Assembly> products;
  for (const Chunk& c : chunks_) {
    if (c.t_s > until_s) continue;
    Assembly& a = products[{c.packet.source_id, c.packet.product_id}];
    if (!a.first) a.first = &c.packet;
    a.chunks.emplace(c.packet.chunk_index, &c.packet);
  }
  std::vector<Decoded> out;
  for (const auto& [key, a] : products) {
    if (!is_gmm(a.first->data_class) || a.chunks.size() != a.first->chunk_count) continue;
    std::vector<std::uint8_t> bytes;
    for (const auto& [i, p] : a.chunks) bytes.insert(bytes.end(), p->payload.begin(), p->payload.end());
    if (bytes.size() != a.first->total_bytes) {
      if (errors)
        errors->push_back("product " + std::to_string(a.first->product_id) + ": " +
                          std::to_string(bytes.size()) + " bytes, expected " +
                          std::to_string(a.first->total_bytes));
      continue;
    }
    ProductDecodeResult r = decode_gmm_product(a.first->data_class, bytes);
    if (!r) {
      if (errors) errors->push_back("product " + std::to_string(a.first->product_id) + ": " + r.error);
      continue;
    }
    out.push_back(Decoded{a.first->source_id, a.first->robot_id, a.first->product_id, a.first->robot_sequence,
                          a.first->data_class, std::move(*r.value)});
  }
  std::sort(out.begin(), out.end(), [](const Decoded& x, const Decoded& y) {
    return std::tie(x.robot_id, x.robot_sequence, x.product_id) <
           std::tie(y.robot_id, y.robot_sequence, y.product_id);
  });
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
  return {{"until_s", until_s},
          {"bytes_received", bytes},
          {"bytes_in_transit", in_transit},
          {"packets_received", packets},
          {"products_seen", seen.size()},
          {"products_complete", complete},
          {"gmm_products_decoded", map.size()},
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
}

}  // namespace speleo::relay
