// GmmSampler and standard_normal against closed forms: the normal CDF (Kolmogorov-Smirnov), its tail mass,
// and a mixture's weights, mean and covariance.
#include "speleo/occupancy/gmm_sampler.hpp"

#include "speleo/occupancy/detail/mt64_stream.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

namespace speleo::occupancy {
namespace {

TEST(GmmSampler, StandardNormalFollowsTheNormalCdf) {
  std::mt19937_64 rng(2024);
  const int n = 200000;
  std::vector<double> x(n);
  for (double& v : x) v = standard_normal(rng);
  std::sort(x.begin(), x.end());
  double ks = 0.0;
  for (int i = 0; i < n; ++i) {
    const double cdf = 0.5 * std::erfc(-x[i] / std::sqrt(2.0));
    ks = std::max(
        {ks, std::fabs(cdf - static_cast<double>(i) / n), std::fabs(cdf - static_cast<double>(i + 1) / n)});
  }
  EXPECT_LT(ks, 1.95 / std::sqrt(static_cast<double>(n)));  // the 0.1% critical value
}

TEST(GmmSampler, StandardNormalTailBeyondTheBaseLayer) {
  // Beyond 3.44262 the ziggurat switches to its tail method: the mass there must be the normal's.
  std::mt19937_64 rng(5);
  const int n = 2000000;
  int beyond = 0, beyond_4 = 0;
  for (int i = 0; i < n; ++i) {
    const double v = std::fabs(standard_normal(rng));
    beyond += v > 3.442619855899;
    beyond_4 += v > 4.0;
  }
  const auto expect_count = [&](int count, double threshold) {
    const double p = std::erfc(threshold / std::sqrt(2.0));
    const double mean = n * p, sd = std::sqrt(n * p * (1.0 - p));
    EXPECT_NEAR(count, mean, 5.0 * sd) << "beyond " << threshold;
  };
  expect_count(beyond, 3.442619855899);
  expect_count(beyond_4, 4.0);
}

gmm::GaussianMixture three_blobs() {
  std::vector<gmm::Gaussian> cs(4);
  cs[0].weight = 0.5f;
  cs[0].mean = {0.0f, 0.0f, 0.0f};
  cs[0].cov << 0.04f, 0.01f, 0.0f, 0.01f, 0.02f, 0.005f, 0.0f, 0.005f, 0.03f;
  cs[1].weight = 0.3f;
  cs[1].mean = {5.0f, -1.0f, 2.0f};
  cs[1].cov = Eigen::Vector3f(0.01f, 0.09f, 0.0004f).asDiagonal();
  cs[2].weight = 0.2f;
  cs[2].mean = {-4.0f, 3.0f, -2.0f};
  cs[2].cov << 0.05f, -0.02f, 0.01f, -0.02f, 0.04f, 0.0f, 0.01f, 0.0f, 0.02f;
  cs[3].weight = 0.0f;  // never drawn
  cs[3].mean = {50.0f, 50.0f, 50.0f};
  return gmm::GaussianMixture(cs, 1000);
}

TEST(GmmSampler, MixtureWeightsMeanAndCovarianceMatchTheClosedForm) {
  const gmm::GaussianMixture mixture = three_blobs();
  const GmmSampler sampler(mixture);
  std::mt19937_64 rng(11);
  const int n = 300000;
  const std::vector<Eigen::Vector3f> points = sampler.sample(n, rng);
  ASSERT_EQ(points.size(), static_cast<std::size_t>(n));
  // The blobs lie metres apart with centimetre spreads: the nearest mean names the component.
  std::vector<int> count(4, 0);
  std::vector<Eigen::Vector3d> sum(4, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> outer(4, Eigen::Matrix3d::Zero());
  for (const auto& p : points) {
    int best = 0;
    for (int k = 1; k < 4; ++k) {
      if ((p - mixture.components()[k].mean).squaredNorm() <
          (p - mixture.components()[best].mean).squaredNorm())
        best = k;
    }
    ++count[best];
    sum[best] += p.cast<double>();
    outer[best] += p.cast<double>() * p.cast<double>().transpose();
  }
  EXPECT_EQ(count[3], 0);
  for (int k = 0; k < 3; ++k) {
    const gmm::Gaussian& g = mixture.components()[k];
    const double w = g.weight;
    EXPECT_NEAR(static_cast<double>(count[k]) / n, w, 5.0 * std::sqrt(w * (1.0 - w) / n))
        << "component " << k;
    const Eigen::Vector3d mean = sum[k] / count[k];
    const Eigen::Matrix3d cov = outer[k] / count[k] - mean * mean.transpose();
    const Eigen::Matrix3d sigma = g.cov.cast<double>();
    for (int i = 0; i < 3; ++i) {
      // Standard errors: sqrt(sigma_ii / m) for the mean, sqrt((s_ii s_jj + s_ij^2) / m) for the covariance.
      EXPECT_NEAR(mean[i], g.mean[i], 5.0 * std::sqrt(sigma(i, i) / count[k])) << "component " << k;
      for (int j = 0; j < 3; ++j) {
        const double se = std::sqrt((sigma(i, i) * sigma(j, j) + sigma(i, j) * sigma(i, j)) / count[k]);
        EXPECT_NEAR(cov(i, j), sigma(i, j), 5.0 * se) << "component " << k << " (" << i << ", " << j << ")";
      }
    }
  }
}

TEST(Mt64Stream, ServesTheEnginesNumbersAndAdvancesItByThem) {
  for (const std::size_t count : {0u, 1u, 311u, 312u, 313u, 623u, 624u, 625u, 1000u, 5000u}) {
    std::mt19937_64 engine(77), reference(77);
    for (int i = 0; i < 100; ++i) (void)engine(), (void)reference();  // mid-block
    {
      detail::Mt64Stream stream(engine);
      for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(stream(), reference()) << count << " numbers, #" << i;
      EXPECT_EQ(stream.served(), count);
    }
    for (int i = 0; i < 1000; ++i)
      ASSERT_EQ(engine(), reference()) << "after " << count << " numbers, #" << i;
  }
}

TEST(Mt64Stream, UntemperInvertsTheTempering) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 10000; ++i) {
    const std::uint64_t x = rng();
    EXPECT_EQ(detail::Mt64Stream::untemper(detail::Mt64Stream::temper(x)), x);
  }
}

TEST(GmmSampler, SampleDrawsWhatDrawWouldAndLeavesTheEngineAlike) {
  const GmmSampler sampler(three_blobs());
  std::mt19937_64 a(9), b(9);
  const std::vector<Eigen::Vector3f> points = sampler.sample(20000, a);
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3f q = sampler.draw(b);
    ASSERT_TRUE(p.x() == q.x() && p.y() == q.y() && p.z() == q.z());
  }
  EXPECT_EQ(a(), b());
}

TEST(GmmSampler, RejectsMixturesItCannotSample) {
  EXPECT_THROW(GmmSampler(gmm::GaussianMixture{}), std::invalid_argument);
  gmm::GaussianMixture m = three_blobs();
  m.components()[1].cov(2, 2) = -1.0f;
  EXPECT_THROW(GmmSampler{m}, std::invalid_argument);
  m = three_blobs();
  m.components()[0].weight = -0.1f;
  EXPECT_THROW(GmmSampler{m}, std::invalid_argument);
  m = three_blobs();
  for (auto& g : m.components()) g.weight = 0.0f;
  EXPECT_THROW(GmmSampler{m}, std::invalid_argument);
}

}  // namespace
}  // namespace speleo::occupancy
