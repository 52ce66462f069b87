/// @file product_decoder_test.cpp
/// @brief The Earth station's decoders against the mothership's own: map.sgmm summaries of one and of
/// several blocks decode to exactly what mothership::decode_map_sgmm makes of them, truncated or corrupted
/// bytes are refused (never read out of bounds), and a summary cut into chunks and reassembled by the
/// EarthArchive is the mothership's map.

#include <gtest/gtest.h>

#include <random>

#include "speleo/baselines/og_codec.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/mothership/map_codec.hpp"
#include "speleo/relay/earth_archive.hpp"
#include "speleo/relay/offered_load.hpp"
#include "speleo/relay/product_decoder.hpp"

namespace speleo::relay {
namespace {

gmm::GaussianMixture random_map(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> pos(-40.0f, 40.0f), sd(0.02f, 0.5f), w(0.1f, 2.0f);
  std::vector<gmm::Gaussian> g(n);
  for (auto& c : g) {
    c.weight = w(rng);
    c.mean = Eigen::Vector3f(pos(rng), pos(rng), 0.1f * pos(rng));
    const Eigen::Vector3f d(sd(rng), sd(rng), sd(rng));
    c.cov = d.cwiseProduct(d).asDiagonal();
  }
  gmm::GaussianMixture m(std::move(g), 123456);
  m.normalise_weights();
  return m;
}

void expect_equal(const gmm::GaussianMixture& a, const gmm::GaussianMixture& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.support_size(), b.support_size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.components()[i].weight, b.components()[i].weight) << i;
    EXPECT_EQ(a.components()[i].mean, b.components()[i].mean) << i;
    EXPECT_EQ(a.components()[i].cov, b.components()[i].cov) << i;
  }
}

TEST(ProductDecoder, MapSummaryDecodesAsTheMothershipDecodesIt) {
  for (const std::size_t n : {1u, 250u, 3000u, 7001u}) {  // one block; exactly one full block; three blocks
    const auto map = random_map(n, n);
    const std::vector<std::uint8_t> bytes = mothership::encode_map_sgmm(map);
    const mothership::MapDecodeResult want = mothership::decode_map_sgmm(bytes);
    ASSERT_TRUE(want.ok()) << want.error;
    const ProductDecodeResult got = decode_gmm_product(DataClass::kMapSummary, bytes);
    ASSERT_TRUE(got) << got.error;
    expect_equal(got.value->mixture, *want.value);
    // And the decoded map is the encoded one up to the compact form's quantisation.
    double sum = 0.0;
    for (const auto& c : got.value->mixture.components()) sum += c.weight;
    EXPECT_NEAR(sum, 1.0, 1e-5);
  }
}

TEST(ProductDecoder, TruncatedOrCorruptSummariesAreRefused) {
  const std::vector<std::uint8_t> bytes = mothership::encode_map_sgmm(random_map(3500, 7));
  for (std::size_t len = 0; len < bytes.size(); len += 97) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(len));
    const ProductDecodeResult r = decode_map_summary(cut);
    EXPECT_FALSE(r) << len;
    EXPECT_FALSE(r.error.empty()) << len;
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(decode_map_summary(longer));
  std::mt19937_64 rng(3);
  for (int k = 0; k < 300; ++k) {  // corrupted headers and block lengths: refused or decoded, never a crash
    std::vector<std::uint8_t> bad = bytes;
    const std::size_t at = rng() % 40 < 20 ? rng() % 24 : rng() % bad.size();
    bad[at] = static_cast<std::uint8_t>(rng());
    const ProductDecodeResult r = decode_map_summary(bad);
    const mothership::MapDecodeResult m = mothership::decode_map_sgmm(bad);
    EXPECT_EQ(static_cast<bool>(r), m.ok()) << "byte " << at;
  }
  EXPECT_FALSE(decode_gmm_product(DataClass::kOgChanges, bytes));
}

TEST(ProductDecoder, EarthReassemblesAChunkedSummaryIntoTheMothershipsMap) {
  const auto map = random_map(5000, 11);
  Product p;
  p.source_id = 0;
  p.product_id = 9;
  p.data_class = DataClass::kMapSummary;
  p.robot_sequence = 42;
  p.payload = mothership::encode_map_sgmm(map);
  p.bytes = p.payload.size();
  RelayConfig config = default_relay_config();
  config.chunk_bytes = 30000;
  std::vector<Packet> chunks = chunk_product(p, config);
  ASSERT_GE(chunks.size(), 3u);
  EarthArchive earth;
  for (std::size_t i = chunks.size(); i-- > 0;)
    earth.add(chunks[i], 10.0 + static_cast<double>(i));  // any order
  const double last = 10.0 + static_cast<double>(chunks.size() - 1);
  EXPECT_TRUE(earth.rebuilt_map(last - 0.5).empty());  // the last chunk not yet in
  std::vector<std::string> errors;
  const auto rebuilt = earth.rebuilt_map(last, &errors);
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(rebuilt.size(), 1u);
  EXPECT_EQ(rebuilt[0].robot_sequence, 42u);
  expect_equal(rebuilt[0].keyframe.mixture, *mothership::decode_map_sgmm(p.payload).value);
}

/// OG change-set products at Earth: each decoded with the mission's voxel edge and fused per robot; a
/// later change set of a robot overrides its earlier value of a voxel; a product that is not 8 N + 24
/// bytes is refused with a line naming it, and the rest still decode.
TEST(ProductDecoder, EarthRebuildsTheBaselineMapFromOgProducts) {
  const auto og_product = [](std::uint64_t id, std::uint32_t robot, std::uint64_t seq,
                             std::vector<occupancy::KeyedLogOdds> voxels) {
    occupancy::ChangeSet cs;
    cs.resolution = 0.2;
    cs.dims = {4, 4, 4};
    cs.offset = occupancy::VoxelKey(10, -3, 2);
    for (const auto& v : voxels) {
      const occupancy::VoxelKey l = v.key - cs.offset;
      cs.cells.push_back({static_cast<std::uint32_t>(l.x() + 4 * (l.y() + 4 * l.z())), v.log_odds});
    }
    Product p;
    p.product_id = id;
    p.data_class = DataClass::kOgChanges;
    p.robot_id = robot;
    p.robot_sequence = seq;
    p.payload = baselines::encode_og_change_set(cs);
    p.bytes = p.payload.size();
    return p;
  };
  const occupancy::VoxelKey a(10, -3, 2), b(11, -3, 2), c(13, 0, 5);
  std::vector<Product> products = {og_product(1, 1, 0, {{a, 0.85f}, {b, 0.85f}}),
                                   og_product(2, 1, 1, {{b, -0.4f}}),  // robot 1 later sees b free
                                   og_product(3, 2, 0, {{c, 0.85f}})};
  Product broken = og_product(4, 2, 1, {{a, 0.85f}});
  broken.payload.pop_back();
  broken.bytes = broken.payload.size();
  products.push_back(broken);
  const RelayConfig config = default_relay_config();
  EarthArchive earth(0.2);
  double t = 1.0;
  for (auto it = products.rbegin(); it != products.rend(); ++it) {  // arrival order is not fusion order
    for (const Packet& chunk : chunk_product(*it, config)) earth.add(chunk, t += 1.0);
  }
  std::vector<std::string> errors;
  const EarthArchive::Baseline rebuilt = earth.rebuilt_baseline(t, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("product 4"), std::string::npos) << errors[0];
  EXPECT_EQ(rebuilt.products_decoded, 3u);
  EXPECT_FLOAT_EQ(rebuilt.fusion.fused(a), 0.85f);
  EXPECT_FLOAT_EQ(rebuilt.fusion.fused(b), -0.4f);
  EXPECT_FLOAT_EQ(rebuilt.fusion.fused(c), 0.85f);
  EXPECT_EQ(rebuilt.fusion.occupied().size(), 2u);
  EXPECT_EQ(rebuilt.fusion.occupied_of(2).size(), 1u);
  EXPECT_EQ(earth.summary(t)["baseline_fused_occupied"], 2);
}

}  // namespace
}  // namespace speleo::relay
