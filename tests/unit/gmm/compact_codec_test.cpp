#include "speleo/gmm/compact_codec.hpp"

#include <bit>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::gmm {
namespace {

const geometry::Pose kSensorPose = geometry::Pose::from_xyz_rpy(12.0, -4.0, 1.5, 0.3, -0.2, 1.1);

Eigen::Matrix3f to_float_symmetric(const Eigen::Matrix3d& m) {
  Eigen::Matrix3f f;
  for (int r = 0; r < 3; ++r) {
    for (int c = r; c < 3; ++c) f(r, c) = f(c, r) = static_cast<float>(0.5 * (m(r, c) + m(c, r)));
  }
  return f;
}

/// Orthonormal frame whose first column is @p normal.
Eigen::Matrix3d frame_from_normal(const Eigen::Vector3d& normal, double spin) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d helper = std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  Eigen::Vector3d a = n.cross(helper).normalized();
  Eigen::Vector3d b = n.cross(a);
  const Eigen::Vector3d a2 = std::cos(spin) * a + std::sin(spin) * b;
  const Eigen::Vector3d b2 = n.cross(a2);
  Eigen::Matrix3d f;
  f << n, a2, b2;
  return f;
}

/// @p k thin disc-like components on a rough tunnel wall 2-3 m around the sensor's optical axis, 1-8 m ahead:
/// thin-axis std dev 1-5 mm, in-plane 5-30 cm, normals tilted up to @p max_tilt from the wall's radial
/// direction (any orientation when @p max_tilt >= pi), all in the map frame of a non-identity sensor pose.
KeyframeGmm tunnel_wall(std::size_t k, std::uint64_t seed, double max_tilt = 0.5) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Gaussian> components(k);
  for (Gaussian& g : components) {
    const double theta = 2.0 * std::numbers::pi * u01(rng);
    const double radius = 2.5 + 0.3 * n01(rng);
    const double z = 1.0 + 7.0 * u01(rng);
    const Eigen::Vector3d mean(radius * std::cos(theta), radius * std::sin(theta), z);
    Eigen::Vector3d normal;
    if (max_tilt >= std::numbers::pi) {
      normal = Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    } else {
      const Eigen::Vector3d radial(std::cos(theta), std::sin(theta), 0.0);
      const Eigen::Vector3d axis = radial.cross(Eigen::Vector3d(n01(rng), n01(rng), n01(rng))).normalized();
      normal = Eigen::AngleAxisd(max_tilt * u01(rng), axis) * radial;
    }
    const Eigen::Matrix3d axes = frame_from_normal(normal, 2.0 * std::numbers::pi * u01(rng));
    const Eigen::Vector3d sigma(0.001 + 0.004 * u01(rng), 0.05 + 0.25 * u01(rng), 0.05 + 0.25 * u01(rng));
    const Eigen::Matrix3d cov = axes * sigma.cwiseAbs2().asDiagonal() * axes.transpose();
    g.weight = static_cast<float>(sigma[1] * sigma[2] * (0.5 + u01(rng)));
    g.mean = mean.cast<float>();
    g.cov = to_float_symmetric(cov);
  }
  GaussianMixture mixture(std::move(components), 307200u);
  mixture.normalise_weights();
  return KeyframeGmm{mixture.transformed(kSensorPose), kSensorPose};
}

/// Mean log-likelihood lost per point: samples from the original, scored by the original and the decoded.
double fidelity_cost(const KeyframeGmm& original, const KeyframeGmm& decoded, std::size_t points,
                     std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::vector<Eigen::Vector3f> x = original.mixture.sample(points, rng);
  return original.mixture.mean_log_likelihood(x) - decoded.mixture.mean_log_likelihood(x);
}

KeyframeGmm decode_or_fail(const std::vector<std::uint8_t>& bytes) {
  DecodeResult r = decode_compact(bytes);
  EXPECT_TRUE(r.ok()) << r.error;
  if (!r.ok()) return {};
  return std::move(*r.value);
}

void put_f32(std::vector<std::uint8_t>& bytes, std::size_t at, float v) {
  const auto u = std::bit_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (8 * i));
}

TEST(CompactCodec, SizeFormulaIsExactAndUnderBudget) {
  static_assert(encoded_size_bytes(100) == 1768);
  static_assert(encoded_size_bytes(100) <= 2100);
  for (std::size_t k : {0u, 1u, 2u, 17u, 100u, 500u, 4096u}) {
    EXPECT_EQ(encode_compact(tunnel_wall(k, k)).size(), 68 + 17 * k) << "K = " << k;
    EXPECT_EQ(encode_compact(tunnel_wall(k, k)).size(), encoded_size_bytes(k));
  }
  EXPECT_LE(encode_compact(tunnel_wall(100, 1)).size(), 2100u);
}

TEST(CompactCodec, HeaderFieldsAreWhereTheLayoutSays) {
  const std::vector<std::uint8_t> bytes = encode_compact(tunnel_wall(100, 2));
  EXPECT_EQ(bytes[0], 'S');
  EXPECT_EQ(bytes[1], 'G');
  EXPECT_EQ(bytes[2], 'M');
  EXPECT_EQ(bytes[3], 'C');
  EXPECT_EQ(bytes[4], kCompactVersion);
  EXPECT_EQ(bytes[5], 0);
  EXPECT_EQ(bytes[6] | (bytes[7] << 8), 100);
  EXPECT_EQ(bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (bytes[11] << 24), 307200);
}

TEST(CompactCodec, RoundTripKeepsStructureAndIsCloseComponentByComponent) {
  const KeyframeGmm kf = tunnel_wall(100, 3);
  const KeyframeGmm back = decode_or_fail(encode_compact(kf));
  ASSERT_EQ(back.mixture.size(), 100u);
  EXPECT_EQ(back.mixture.support_size(), kf.mixture.support_size());
  EXPECT_EQ(back.mixture.validate(1e-5), "");
  EXPECT_EQ(back.sensor_pose.to_wire(), kf.sensor_pose.to_wire());
  for (std::size_t c = 0; c < kf.mixture.size(); ++c) {
    const Gaussian& a = kf.mixture.components()[c];
    const Gaussian& b = back.mixture.components()[c];
    EXPECT_LT((a.mean - b.mean).norm(), 2e-4f) << c;  // box < 12 m over 16 bits: half a step is < 0.1 mm
    EXPECT_LT((a.cov - b.cov).norm(), 0.05f * a.cov.norm()) << c;
    EXPECT_NEAR(b.weight, a.weight, 1e-3f * a.weight + 1e-6f) << c;
    EXPECT_TRUE(b.cov.isApprox(b.cov.transpose(), 0.0f)) << "exactly symmetric";
  }
  // Deterministic: the same input always gives the same bytes.
  EXPECT_EQ(encode_compact(kf), encode_compact(kf));
}

TEST(CompactCodec, FidelityCostOnTunnelWallIsBelowTwoHundredthsOfANat) {
  double worst = 0.0;
  for (std::uint64_t seed = 10; seed < 13; ++seed) {
    const KeyframeGmm kf = tunnel_wall(100, seed);
    ASSERT_EQ(kf.mixture.validate(), "");
    const KeyframeGmm back = decode_or_fail(encode_compact(kf));
    const double cost = fidelity_cost(kf, back, 60000, seed);
    std::cout << "[ compact ] tunnel wall seed " << seed << ": " << encode_compact(kf).size()
              << " bytes, cost " << cost << " nats/point\n";
    RecordProperty("cost_nats_seed_" + std::to_string(seed), std::to_string(cost));
    worst = std::max(worst, cost);
  }
  EXPECT_LE(worst, 0.02);
}

TEST(CompactCodec, FidelityCostWithArbitraryOrientationsIsBelowTwoHundredthsOfANat) {
  const KeyframeGmm kf = tunnel_wall(100, 20, std::numbers::pi);
  const KeyframeGmm back = decode_or_fail(encode_compact(kf));
  const double cost = fidelity_cost(kf, back, 60000, 21);
  std::cout << "[ compact ] random orientations: cost " << cost << " nats/point\n";
  EXPECT_LE(cost, 0.02);
}

TEST(CompactCodec, ExtremeAnisotropyStillDecodesToPositiveDefiniteCovariances) {
  std::mt19937_64 rng(30);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Gaussian> components;
  for (double thin : {1e-6, 1e-5, 1e-4, 1e-3}) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Matrix3d axes = frame_from_normal(Eigen::Vector3d(n01(rng), n01(rng), n01(rng)), n01(rng));
      const Eigen::Vector3d sigma(thin, 2.0, 5.0);
      Gaussian g;
      g.weight = 1.0f;
      g.mean = Eigen::Vector3f(static_cast<float>(n01(rng)), 3.0f, 4.0f);
      g.cov = to_float_symmetric(axes * sigma.cwiseAbs2().asDiagonal() * axes.transpose()) +
              Eigen::Matrix3f::Identity() * 1e-10f;
      components.push_back(g);
    }
  }
  GaussianMixture mixture(std::move(components), 10u);
  mixture.normalise_weights();
  const KeyframeGmm kf{mixture, kSensorPose};
  const KeyframeGmm back = decode_or_fail(encode_compact(kf));
  EXPECT_EQ(back.mixture.validate(), "");
}

TEST(CompactCodec, EmptyAndSingleComponentMixturesRoundTrip) {
  const KeyframeGmm empty{GaussianMixture({}, 0u), kSensorPose};
  const KeyframeGmm back_empty = decode_or_fail(encode_compact(empty));
  EXPECT_TRUE(back_empty.mixture.empty());
  const KeyframeGmm one = tunnel_wall(1, 40);
  const KeyframeGmm back_one = decode_or_fail(encode_compact(one));
  ASSERT_EQ(back_one.mixture.size(), 1u);
  EXPECT_LT((back_one.mixture.components()[0].mean - one.mixture.components()[0].mean).norm(), 1e-5f);
  EXPECT_FLOAT_EQ(back_one.mixture.components()[0].weight, 1.0f);
}

TEST(CompactCodec, EncoderRefusesWhatItCannotWrite) {
  EXPECT_THROW((void)encode_compact(tunnel_wall(kMaxWireComponents + 1, 50)), std::invalid_argument);
  KeyframeGmm nan = tunnel_wall(3, 51);
  nan.mixture.components()[1].mean.y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW((void)encode_compact(nan), std::invalid_argument);
  KeyframeGmm negative = tunnel_wall(3, 52);
  negative.mixture.components()[0].weight = -0.1f;
  EXPECT_THROW((void)encode_compact(negative), std::invalid_argument);
  KeyframeGmm zero = tunnel_wall(3, 53);
  for (Gaussian& g : zero.mixture.components()) g.weight = 0.0f;
  EXPECT_THROW((void)encode_compact(zero), std::invalid_argument);
  KeyframeGmm far = tunnel_wall(3, 54);
  far.mixture.components()[2].mean.x() = 3e9f;  // beyond +-1e9 m of the sensor
  EXPECT_THROW((void)encode_compact(far), std::invalid_argument);
}

TEST(CompactCodec, DecoderRejectsEveryTruncationAndTrailingBytes) {
  const std::vector<std::uint8_t> bytes = encode_compact(tunnel_wall(100, 60));
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    const DecodeResult r = decode_compact(prefix);  // own allocation, so a sanitizer sees any overread
    ASSERT_FALSE(r.ok()) << "prefix of " << n << " bytes";
    ASSERT_FALSE(r.error.empty());
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  const DecodeResult r = decode_compact(longer);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("trailing"), std::string::npos) << r.error;
}

TEST(CompactCodec, DecoderRejectsCorruptHeaders) {
  const std::vector<std::uint8_t> good = encode_compact(tunnel_wall(10, 70));
  ASSERT_TRUE(decode_compact(good).ok());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* name;
    std::function<void(std::vector<std::uint8_t>&)> corrupt;
    const char* expect;  // part of the error message
  };
  const std::vector<Case> cases = {
      {"wrong magic", [](auto& b) { b[0] = 'X'; }, "magic"},
      {"wrong version", [](auto& b) { b[4] = 2; }, "version"},
      {"version zero", [](auto& b) { b[4] = 0; }, "version"},
      {"reserved flags", [](auto& b) { b[5] = 1; }, "flags"},
      {"K one more than written", [](auto& b) { b[6] = 11; }, "truncated"},
      {"K one less than written", [](auto& b) { b[6] = 9; }, "trailing"},
      {"NaN in pose", [&](auto& b) { put_f32(b, 12 + 4 * 4, nan); }, "pose"},
      {"inf in pose", [&](auto& b) { put_f32(b, 12, inf); }, "pose"},
      {"NaN in box min", [&](auto& b) { put_f32(b, 40, nan); }, "box"},
      {"inf in box max", [&](auto& b) { put_f32(b, 56, inf); }, "box"},
      {"box max below min", [&](auto& b) { put_f32(b, 48, -1e6f); }, "box"},
      // Found by fuzzing (tests/fuzz/corpus/compact_codec/regression-pose-near-float-max): coordinates near
      // FLT_MAX decoded, then overflowed float32 on the way back to the sensor frame when re-encoded.
      {"pose beyond 1e9 m", [&](auto& b) { put_f32(b, 16, 3e38f); }, "pose"},
      {"box min beyond 1e9 m", [&](auto& b) { put_f32(b, 36, -2e9f); }, "box"},
      {"box max beyond 1e9 m", [&](auto& b) { put_f32(b, 56, 3.4e38f); }, "box"},
      {"NaN in ln sigma min", [&](auto& b) { put_f32(b, 60, nan); }, "sigma"},
      {"NaN in ln sigma max", [&](auto& b) { put_f32(b, 64, nan); }, "sigma"},
      {"ln sigma range reversed", [&](auto& b) { put_f32(b, 64, -13.0f); }, "sigma"},
      {"ln sigma above limit", [&](auto& b) { put_f32(b, 64, 50.0f); }, "sigma"},
      {"ln sigma below limit", [&](auto& b) { put_f32(b, 60, -50.0f); }, "sigma"},
      {"reserved rotation bit", [](auto& b) { b[68 + 14] |= 0x80; }, "reserved rotation"},
      {"impossible quaternion",
       [](auto& b) {
         for (std::size_t i = 68 + 9; i < 68 + 15; ++i) b[i] = 0xFF;
         b[68 + 14] = 0x7F;
       },
       "quaternion"},
      {"all weights zero",
       [](auto& b) {
         for (std::size_t c = 0; c < 10; ++c) b[68 + 17 * c + 15] = b[68 + 17 * c + 16] = 0;
       },
       "weights"},
  };
  for (const Case& c : cases) {
    std::vector<std::uint8_t> bad = good;
    c.corrupt(bad);
    const DecodeResult r = decode_compact(bad);
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_NE(r.error.find(c.expect), std::string::npos) << c.name << ": " << r.error;
  }
}

TEST(CompactCodec, DecoderRejectsMoreComponentsThanTheCap) {
  std::vector<std::uint8_t> bytes = encode_compact(tunnel_wall(1, 80));
  const std::size_t k = kMaxWireComponents + 1;
  bytes[6] = static_cast<std::uint8_t>(k & 0xFF);
  bytes[7] = static_cast<std::uint8_t>(k >> 8);
  bytes.resize(encoded_size_bytes(k), 0);  // even with the full length present
  const DecodeResult r = decode_compact(bytes);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("cap"), std::string::npos) << r.error;
  bytes[6] = bytes[7] = 0xFF;  // 65535, the most a uint16 says, with a short buffer
  EXPECT_FALSE(decode_compact(bytes).ok());
}

TEST(CompactCodec, RandomCorruptionNeverCrashesAndNeverYieldsAnInvalidMixture) {
  std::mt19937_64 rng(90);
  const std::vector<std::uint8_t> good = encode_compact(tunnel_wall(20, 90));
  std::size_t accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::uint8_t> bytes = good;
    const int flips = 1 + trial % 6;
    for (int f = 0; f < flips; ++f) {
      // Skip the magic/version most of the time so corruption reaches the body.
      const std::size_t at = trial % 4 == 0 ? rng() % bytes.size() : 6 + rng() % (bytes.size() - 6);
      bytes[at] = static_cast<std::uint8_t>(rng());
    }
    if (trial % 7 == 0) bytes.resize(rng() % (bytes.size() + 20), static_cast<std::uint8_t>(rng()));
    const DecodeResult r = decode_compact(bytes);
    if (r.ok()) {
      ++accepted;
      EXPECT_EQ(r.value->mixture.validate(), "");
      EXPECT_TRUE(r.error.empty());
    } else {
      EXPECT_FALSE(r.error.empty());
    }
  }
  EXPECT_GT(accepted, 0u);  // the body has no checksum: most corruptions decode to some valid mixture
}

}  // namespace
}  // namespace speleo::gmm
