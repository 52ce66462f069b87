/// @file offered_load.cpp
/// @brief Chunking and the scripted load.

#include "speleo/relay/offered_load.hpp"

#include <algorithm>
#include <random>

#include "speleo/gmm/compact_codec.hpp"

namespace speleo::relay {

std::vector<Packet> chunk_product(const Product& product, const RelayConfig& config) {
  const std::uint64_t n =
      std::max<std::uint64_t>(1, (product.bytes + config.chunk_bytes - 1) / config.chunk_bytes);
  std::vector<Packet> out;
  out.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    Packet p;
    p.source_id = product.source_id;
    p.product_id = product.product_id;
    p.uid = packet_uid(product.source_id, product.product_id, static_cast<std::uint32_t>(i));
    p.data_class = product.data_class;
    p.robot_id = product.robot_id;
    p.robot_sequence = product.robot_sequence;
    p.priority = config.of(product.data_class).priority;
    p.offered_s = product.offered_s;
    p.deadline_s = product.deadline_s;
    p.chunk_index = static_cast<std::uint32_t>(i);
    p.chunk_count = static_cast<std::uint32_t>(n);
    p.total_bytes = product.bytes;
    const std::uint64_t begin = i * config.chunk_bytes;
    const std::uint64_t end = std::min<std::uint64_t>(product.bytes, begin + config.chunk_bytes);
    p.payload_bytes = end - begin;
    if (!product.payload.empty())
      p.payload.assign(product.payload.begin() + static_cast<std::ptrdiff_t>(begin),
                       product.payload.begin() + static_cast<std::ptrdiff_t>(end));
    out.push_back(std::move(p));
  }
  return out;
}

gmm::KeyframeGmm test_keyframe(std::uint32_t robot_id, std::uint64_t sequence, std::size_t components) {
  std::mt19937_64 rng(robot_id * 1000003ull + sequence * 7919ull + 17);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f), s(0.01f, 0.3f), w(0.1f, 1.0f);
  std::vector<gmm::Gaussian> g(components);
  for (auto& c : g) {
    c.weight = w(rng);
    c.mean = Eigen::Vector3f(u(rng), u(rng), u(rng)) + Eigen::Vector3f(static_cast<float>(sequence), 0, 0);
    const Eigen::Vector3f d(s(rng), s(rng), s(rng));
    c.cov = d.cwiseProduct(d).asDiagonal();
  }
  gmm::KeyframeGmm kf;
  kf.mixture = gmm::GaussianMixture(std::move(g), 1000);
  kf.mixture.normalise_weights();
  kf.sensor_pose =
      geometry::Pose::from_xyz_rpy(static_cast<double>(sequence), 0.5 * robot_id, 1.0, 0, 0, 0.1);
  return kf;
}

std::vector<std::uint8_t> test_payload(DataClass c, std::uint32_t robot_id, std::uint64_t sequence,
                                       std::uint64_t bytes) {
  if (c == DataClass::kKeyframe || c == DataClass::kMapSummary) {
    return gmm::encode_compact(test_keyframe(robot_id, sequence, (bytes - gmm::kCompactHeaderBytes) / 17));
  }
  std::vector<std::uint8_t> out(bytes);
  std::mt19937_64 rng(robot_id * 31ull + sequence);
  for (auto& b : out) b = static_cast<std::uint8_t>(rng());
  return out;
}

std::vector<Product> scripted_products(const RelayConfig& config, bool with_payload,
                                       std::uint32_t source_id) {
  struct Item {
    double t;
    std::size_t gen;
    std::uint32_t k;
  };
  std::vector<Item> items;
  for (std::size_t g = 0; g < config.load.size(); ++g) {
    for (std::uint32_t k = 0; k < config.load[g].count; ++k)
      items.push_back({config.load[g].start_s + k * config.load[g].every_s, g, k});
  }
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.t < b.t; });
  std::vector<Product> out;
  out.reserve(items.size());
  for (const Item& it : items) {
    const LoadGenerator& g = config.load[it.gen];
    Product p;
    p.source_id = source_id;
    p.product_id = out.size();
    p.data_class = g.data_class;
    p.robot_id = g.robot_id;
    p.robot_sequence = it.k;
    p.offered_s = it.t;
    const double rel = config.of(g.data_class).deadline_s;
    p.deadline_s = g.deadline_s ? *g.deadline_s + it.k * g.every_s : (rel > 0.0 ? it.t + rel : kNoDeadline);
    p.bytes = g.bytes;
    if (with_payload) p.payload = test_payload(g.data_class, g.robot_id, it.k, g.bytes);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace speleo::relay
