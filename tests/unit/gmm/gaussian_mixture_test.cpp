#include "speleo/gmm/gaussian_mixture.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace speleo::gmm {
namespace {

/// A mixture of anisotropic components with random orientations (seeded).
GaussianMixture random_mixture(int k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::uniform_real_distribution<float> s(0.02f, 0.4f);
  std::vector<Gaussian> comps;
  float wsum = 0.0f;
  for (int i = 0; i < k; ++i) {
    Gaussian g;
    g.weight = 0.2f + std::abs(u(rng));
    wsum += g.weight;
    g.mean = Eigen::Vector3f(u(rng), u(rng), u(rng) + 3.0f);
    std::normal_distribution<float> q(0.0f, 1.0f);  // a uniformly random rotation, from this test's own rng
    const Eigen::Matrix3f r =
        Eigen::Quaternionf(q(rng), q(rng), q(rng), q(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3f sd(s(rng), s(rng), 0.01f);
    g.cov = r * sd.cwiseProduct(sd).asDiagonal() * r.transpose();
    g.cov = 0.5f * (g.cov + g.cov.transpose()).eval();
    comps.push_back(g);
  }
  for (auto& g : comps) g.weight /= wsum;
  return GaussianMixture(comps, 1000);
}

/// The density written out from the formula, in long double, no shared code with the library.
long double naive_density(const GaussianMixture& m, const Eigen::Vector3f& x) {
  long double p = 0.0L;
  for (const auto& g : m.components()) {
    const Eigen::Matrix3d cov = g.cov.cast<double>();
    const Eigen::Vector3d d = x.cast<double>() - g.mean.cast<double>();
    const double maha = d.dot(cov.inverse() * d);
    p += static_cast<long double>(g.weight) * std::exp(-0.5L * maha) /
         std::sqrt(std::pow(2.0L * M_PI, 3) * static_cast<long double>(cov.determinant()));
  }
  return p;
}

TEST(GaussianMixture, LogLikelihoodMatchesANaiveSumOfDensities) {
  const GaussianMixture m = random_mixture(12, 1);
  std::mt19937_64 rng(2);
  const auto pts = m.sample(500, rng);
  long double total = 0.0L;
  for (const auto& p : pts) {
    const long double naive = std::log(naive_density(m, p));
    EXPECT_NEAR(m.log_likelihood(p), static_cast<double>(naive), 1e-9 * std::max(1.0L, std::abs(naive)));
    total += naive;
  }
  EXPECT_NEAR(m.mean_log_likelihood(pts), static_cast<double>(total / pts.size()), 1e-9);
}

TEST(GaussianMixture, LogLikelihoodStaysFiniteFarFromEveryComponent) {
  const GaussianMixture m = random_mixture(4, 3);
  const double ll = m.log_likelihood(Eigen::Vector3f(500.0f, 0.0f, 0.0f));
  EXPECT_TRUE(std::isfinite(ll));  // a naive sum underflows to log(0) here; log-sum-exp must not
  EXPECT_LT(ll, -1e4);
}

TEST(GaussianMixture, SampleMomentsMatchTheModel) {
  const GaussianMixture m = random_mixture(6, 4);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& g : m.components()) {
    mean += g.weight * g.mean.cast<double>();
    second += g.weight * (g.cov.cast<double>() + g.mean.cast<double>() * g.mean.cast<double>().transpose());
  }
  const Eigen::Matrix3d cov = second - mean * mean.transpose();
  std::mt19937_64 rng(5);
  const std::size_t n = 400000;
  const auto pts = m.sample(n, rng);
  Eigen::Vector3d sm = Eigen::Vector3d::Zero();
  for (const auto& p : pts) sm += p.cast<double>();
  sm /= static_cast<double>(n);
  Eigen::Matrix3d sc = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) sc += (p.cast<double>() - sm) * (p.cast<double>() - sm).transpose();
  sc /= static_cast<double>(n - 1);
  // Standard error of a mean is sigma / sqrt(n); allow 5 of them.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sm(i), mean(i), 5.0 * std::sqrt(cov(i, i) / n));
  EXPECT_LT((sc - cov).norm(), 0.01 * cov.norm());
}

TEST(GaussianMixture, TransformFollowsEquationOne) {
  const GaussianMixture m = random_mixture(5, 6);
  const geometry::Pose t = geometry::Pose::from_xyz_rpy(1.0, -2.0, 0.5, 0.3, -0.2, 1.1);
  const GaussianMixture mt = m.transformed(t);
  const Eigen::Matrix3d r = t.rotation();
  for (std::size_t k = 0; k < m.size(); ++k) {
    const auto& a = m.components()[k];
    const auto& b = mt.components()[k];
    EXPECT_LT((b.mean.cast<double>() - (r * a.mean.cast<double>() + t.translation())).norm(), 1e-5);
    EXPECT_LT((b.cov.cast<double>() - r * a.cov.cast<double>() * r.transpose()).norm(), 1e-6);
    EXPECT_EQ(a.weight, b.weight);
  }
  EXPECT_EQ(mt.support_size(), m.support_size());
}

TEST(GaussianMixture, TransformThenSampleMatchesSampleThenTransform) {
  const GaussianMixture m = random_mixture(5, 7);
  const geometry::Pose t = geometry::Pose::from_xyz_rpy(-3.0, 1.0, 2.0, 0.0, 0.4, -0.9);
  std::mt19937_64 rng_a(8), rng_b(9);
  const std::size_t n = 200000;
  const auto a = m.transformed(t).sample(n, rng_a);
  auto b = m.sample(n, rng_b);
  for (auto& p : b) p = t.apply(p.cast<double>()).cast<float>();
  auto moments = [](const std::vector<Eigen::Vector3f>& pts) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : pts) mean += p.cast<double>();
    mean /= static_cast<double>(pts.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : pts) cov += (p.cast<double>() - mean) * (p.cast<double>() - mean).transpose();
    return std::make_pair(mean, Eigen::Matrix3d(cov / static_cast<double>(pts.size())));
  };
  const auto [ma, ca] = moments(a);
  const auto [mb, cb] = moments(b);
  EXPECT_LT((ma - mb).norm(), 0.02);
  EXPECT_LT((ca - cb).norm(), 0.02 * ca.norm());
  // And both sets are explained equally well by the transformed model.
  const GaussianMixture mt = m.transformed(t);
  EXPECT_NEAR(mt.mean_log_likelihood(a), mt.mean_log_likelihood(b), 0.02);
}

TEST(GaussianMixture, MergeWeightsBySupportSize) {
  GaussianMixture a = random_mixture(3, 10);
  GaussianMixture b = random_mixture(2, 11);
  a.set_support_size(300);
  b.set_support_size(100);
  const GaussianMixture m = merge({a, b});
  ASSERT_EQ(m.size(), 5u);
  EXPECT_EQ(m.support_size(), 400u);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_FLOAT_EQ(m.components()[k].weight, a.components()[k].weight * 0.75f);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_FLOAT_EQ(m.components()[3 + k].weight, b.components()[k].weight * 0.25f);
  }
  EXPECT_TRUE(m.validate().empty()) << m.validate();
  // The merged density is the support-weighted average of the two densities.
  std::mt19937_64 rng(13);
  for (const Eigen::Vector3f& x : a.sample(20, rng)) {
    const double la = std::log(0.75) + a.log_likelihood(x), lb = std::log(0.25) + b.log_likelihood(x);
    const double hi = std::max(la, lb);
    const double expected = hi + std::log(std::exp(la - hi) + std::exp(lb - hi));
    EXPECT_NEAR(m.log_likelihood(x), expected, 1e-5 * std::max(1.0, std::abs(expected)));
  }
}

TEST(GaussianMixture, ValidateNamesTheBrokenComponent) {
  GaussianMixture m = random_mixture(3, 12);
  EXPECT_TRUE(m.validate().empty());
  m.components()[1].cov(0, 0) = -1.0f;
  EXPECT_NE(m.validate().find("component 1"), std::string::npos) << m.validate();
  m = random_mixture(3, 12);
  m.components()[2].mean.x() = NAN;
  EXPECT_NE(m.validate().find("component 2"), std::string::npos);
  m = random_mixture(3, 12);
  m.components()[0].weight += 0.5f;
  EXPECT_NE(m.validate().find("sum"), std::string::npos);
}

}  // namespace
}  // namespace speleo::gmm
