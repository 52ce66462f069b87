#include "speleo/gmm/wire_size.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::gmm {
namespace {

/// A valid mixture of @p k components with random means, covariances and weights, seen from a non-identity
/// pose.
KeyframeGmm random_keyframe(std::size_t k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Gaussian> components(k);
  for (Gaussian& g : components) {
    g.weight = static_cast<float>(0.5 + 0.5 * (u(rng) + 1.0));
    g.mean = Eigen::Vector3f(static_cast<float>(5.0 * u(rng)), static_cast<float>(5.0 * u(rng)),
                             static_cast<float>(5.0 * u(rng)));
    Eigen::Matrix3d a = Eigen::Matrix3d::NullaryExpr([&] { return 0.2 * u(rng); });
    const Eigen::Matrix3d cov = a * a.transpose() + 1e-4 * Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c) g.cov(r, c) = g.cov(c, r) = static_cast<float>(cov(r, c));
    }
  }
  GaussianMixture mixture(std::move(components), 123456u);
  mixture.normalise_weights();
  return KeyframeGmm{std::move(mixture), geometry::Pose::from_xyz_rpy(3.0, -1.5, 0.7, 0.4, -0.3, 2.0)};
}

bool same_bits(float a, float b) {
  return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
}

void put_f32(std::vector<std::uint8_t>& bytes, std::size_t at, float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (8 * i));
}

float get_f32(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i)
    u |= static_cast<std::uint32_t>(bytes[at + static_cast<std::size_t>(i)]) << (8 * i);
  return std::bit_cast<float>(u);
}

TEST(PaperWireSize, FormulaIsFortyBytesPerComponentPlusTwentyEight) {
  static_assert(paper_bytes(100) == 4028);
  EXPECT_EQ(paper_bytes(0), 28u);
  EXPECT_EQ(paper_bytes(1), 68u);
  EXPECT_EQ(paper_bytes(100), 4028u);
}

TEST(PaperWireSize, RealEncoderWritesExactly4028BytesForHundredComponents) {
  EXPECT_EQ(encode_paper(random_keyframe(100, 1)).size(), 4028u);
}

TEST(PaperWireSize, StreamLengthIs40KPlus28ForSeveralK) {
  for (std::size_t k : {0u, 1u, 2u, 7u, 50u, 100u, 333u, 1000u, 4096u}) {
    EXPECT_EQ(encode_paper(random_keyframe(k, k + 7)).size(), 40 * k + 28) << "K = " << k;
  }
}

TEST(PaperWireSize, FieldOrderIsSupportPoseThenWeightMeanUpperTriangle) {
  const KeyframeGmm kf = random_keyframe(3, 2);
  const std::vector<std::uint8_t> bytes = encode_paper(kf);
  EXPECT_EQ(bytes[0] | (bytes[1] << 8) | (bytes[2] << 16) | (bytes[3] << 24), 123456);
  const geometry::PoseWire wire = kf.sensor_pose.to_wire();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_TRUE(same_bits(get_f32(bytes, 4 + 4 * i), wire[i]));
  const Gaussian& g = kf.mixture.components()[2];
  const std::size_t at = 28 + 2 * 40;
  EXPECT_TRUE(same_bits(get_f32(bytes, at), g.weight));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 4), g.mean.x()));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 12), g.mean.z()));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 16), g.cov(0, 0)));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 20), g.cov(0, 1)));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 24), g.cov(0, 2)));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 28), g.cov(1, 1)));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 32), g.cov(1, 2)));
  EXPECT_TRUE(same_bits(get_f32(bytes, at + 36), g.cov(2, 2)));
}

TEST(PaperWireSize, RoundTripIsBitExact) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const KeyframeGmm kf = random_keyframe(100, seed);
    const std::vector<std::uint8_t> bytes = encode_paper(kf);
    const DecodeResult r = decode_paper(bytes);
    ASSERT_TRUE(r.ok()) << r.error;
    const KeyframeGmm& back = *r.value;
    EXPECT_EQ(back.mixture.support_size(), kf.mixture.support_size());
    ASSERT_EQ(back.mixture.size(), kf.mixture.size());
    for (std::size_t c = 0; c < kf.mixture.size(); ++c) {
      const Gaussian& a = kf.mixture.components()[c];
      const Gaussian& b = back.mixture.components()[c];
      EXPECT_TRUE(same_bits(a.weight, b.weight));
      for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a.mean[i], b.mean[i]));
      for (int i = 0; i < 9; ++i) EXPECT_TRUE(same_bits(a.cov(i), b.cov(i)));
    }
    EXPECT_LT(back.sensor_pose.distance_to(kf.sensor_pose), 1e-6);
    EXPECT_LT(back.sensor_pose.angle_to(kf.sensor_pose), 1e-6);
    // The decoded keyframe encodes to the very same bytes.
    EXPECT_EQ(encode_paper(back), bytes);
  }
}

TEST(PaperWireSize, DecoderRejectsEveryTruncationAndTrailingByte) {
  const std::vector<std::uint8_t> bytes = encode_paper(random_keyframe(5, 3));
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    const DecodeResult r = decode_paper(prefix);  // own allocation, so a sanitizer sees any overread
    if (n == paper_bytes(0)) {
      // The paper form has no count: support + pose alone is a well-formed empty keyframe. Cutting at a later
      // component boundary is caught only because the remaining weights no longer sum to 1.
      ASSERT_TRUE(r.ok()) << r.error;
      EXPECT_TRUE(r.value->mixture.empty());
      continue;
    }
    EXPECT_FALSE(r.ok()) << "prefix of " << n << " bytes";
    EXPECT_FALSE(r.error.empty());
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(decode_paper(longer).ok());
}

TEST(PaperWireSize, DecoderRejectsMoreComponentsThanTheCap) {
  std::vector<std::uint8_t> bytes(paper_bytes(kMaxWireComponents + 1), 0);
  const DecodeResult r = decode_paper(bytes);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("cap"), std::string::npos) << r.error;
  EXPECT_THROW((void)encode_paper(random_keyframe(kMaxWireComponents + 1, 4)), std::invalid_argument);
}

TEST(PaperWireSize, DecoderRejectsBadNumbers) {
  const std::vector<std::uint8_t> good = encode_paper(random_keyframe(4, 5));
  ASSERT_TRUE(decode_paper(good).ok());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* name;
    std::size_t at;
    float value;
  };
  const Case cases[] = {
      {"NaN in pose", 4 + 8, nan},
      {"inf in pose", 4 + 16, inf},
      {"NaN weight", 28 + 40, nan},
      {"NaN mean", 28 + 40 + 8, nan},
      {"inf cov", 28 + 40 + 20, inf},
      {"negative weight", 28, -0.25f},
      {"weights do not sum to 1", 28, 5.0f},
      {"negative variance", 28 + 16, -1.0f},
      {"off-diagonal too large (not PD)", 28 + 20, 1e3f},
  };
  for (const Case& c : cases) {
    std::vector<std::uint8_t> bad = good;
    put_f32(bad, c.at, c.value);
    const DecodeResult r = decode_paper(bad);
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_FALSE(r.error.empty()) << c.name;
  }
}

TEST(PaperWireSize, RandomBytesNeverCrashTheDecoder) {
  std::mt19937_64 rng(6);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::vector<std::uint8_t> good = encode_paper(random_keyframe(6, 6));
  for (int trial = 0; trial < 5000; ++trial) {
    std::vector<std::uint8_t> bytes = good;
    const int flips = 1 + trial % 8;
    for (int f = 0; f < flips; ++f)
      bytes[static_cast<std::size_t>(rng() % bytes.size())] = static_cast<std::uint8_t>(byte(rng));
    const DecodeResult r = decode_paper(bytes);
    if (r.ok())
      EXPECT_EQ(r.value->mixture.validate(), "");
    else
      EXPECT_FALSE(r.error.empty());
  }
}

}  // namespace
}  // namespace speleo::gmm
