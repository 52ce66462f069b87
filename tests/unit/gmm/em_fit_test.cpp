#include "speleo/gmm/em_fit.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "speleo/gmm/reference_em.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::gmm {
namespace {

sensors::PointCloud tunnel_points(int step = 4) {
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect().decimated(step));
  return camera.to_points(sensors::SyntheticTunnel().render(camera));
}

/// Points drawn from a known mixture of well-separated blobs.
GaussianMixture blob_truth() {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<float> entry(-0.3f, 0.3f);
  std::vector<Gaussian> comps;
  for (int i = 0; i < 4; ++i) {
    Gaussian g;
    g.weight = 0.25f;
    g.mean = Eigen::Vector3f(3.0f * i, (i % 2) * 2.0f, 1.0f);
    Eigen::Matrix3f a;  // entries in [-0.3, 0.3] from a seeded generator, not Eigen's global std::rand
    for (int e = 0; e < 9; ++e) a(e / 3, e % 3) = entry(rng);
    g.cov = a * a.transpose() + Eigen::Matrix3f::Identity() * 0.01f;
    comps.push_back(g);
  }
  return GaussianMixture(comps, 0);
}

TEST(EmFit, RecoversTheMeansOfWellSeparatedBlobs) {
  std::mt19937_64 rng(5);
  const GaussianMixture truth = blob_truth();
  const auto pts = truth.sample(20000, rng);
  EmOptions opt;
  opt.components = 4;
  opt.target_cells = 0;
  const FitResult fit = fit_gmm(pts, opt);
  ASSERT_EQ(fit.mixture.size(), 4u);
  for (const auto& t : truth.components()) {
    double best = 1e9;
    for (const auto& g : fit.mixture.components()) best = std::min(best, double((g.mean - t.mean).norm()));
    EXPECT_LT(best, 0.05);
  }
  EXPECT_NEAR(fit.mixture.mean_log_likelihood(pts), truth.mean_log_likelihood(pts), 0.01);
}

TEST(EmFit, FastFitIsCloseToTheReferenceOnATunnelFrame) {
  const auto pts = tunnel_points(4);  // 160x120
  EmOptions opt;
  opt.components = 30;
  const FitResult fast = fit_gmm(pts, opt);
  const FitResult ref = fit_gmm_reference(pts, opt);
  const double fast_ll = fast.mixture.mean_log_likelihood(pts);
  const double ref_ll = ref.mixture.mean_log_likelihood(pts);
  EXPECT_GT(fast_ll, ref_ll - 0.1) << "fast " << fast_ll << " reference " << ref_ll;
  EXPECT_TRUE(fast.mixture.validate().empty()) << fast.mixture.validate();
  EXPECT_EQ(fast.mixture.support_size(), pts.size());
}

TEST(EmFit, ReferenceLikelihoodNeverDecreasesBetweenIterations) {
  const auto pts = tunnel_points(8);
  EmOptions opt;
  opt.components = 10;
  double previous = -1e300;
  for (int iters = 1; iters <= 8; ++iters) {
    opt.max_iterations = iters;
    opt.tolerance = 0.0;
    const double ll = fit_gmm_reference(pts, opt).fit_log_likelihood;
    EXPECT_GE(ll, previous - 1e-9) << "iteration " << iters;
    previous = ll;
  }
}

TEST(EmFit, RejectsMoreComponentsThanPoints) {
  sensors::PointCloud pts(10, Eigen::Vector3f(1, 2, 3));
  EmOptions opt;
  opt.components = 11;
  EXPECT_THROW((void)fit_gmm(pts, opt), std::invalid_argument);
  EXPECT_THROW((void)fit_gmm_reference(pts, opt), std::invalid_argument);
}

TEST(EmFit, RejectsNonFinitePoints) {
  sensors::PointCloud pts(100, Eigen::Vector3f(1, 2, 3));
  pts[17].x() = std::nanf("");
  EmOptions opt;
  opt.components = 2;
  EXPECT_THROW((void)fit_gmm(pts, opt), std::invalid_argument);
}

TEST(EmFit, CoincidentPointsStillGiveAValidMixture) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  sensors::PointCloud pts(500, Eigen::Vector3f(1, 1, 1));  // half the points on one spot
  for (int i = 0; i < 500; ++i) pts.emplace_back(n(rng), n(rng), n(rng));
  EmOptions opt;
  opt.components = 8;
  const FitResult fit = fit_gmm(pts, opt);
  EXPECT_TRUE(fit.mixture.validate().empty()) << fit.mixture.validate();
  EXPECT_GE(fit.mixture.size(), 1u);
}

TEST(EmFit, SameSeedGivesTheSameMixture) {
  const auto pts = tunnel_points(8);
  EmOptions opt;
  opt.components = 12;
  const auto a = fit_gmm(pts, opt).mixture;
  const auto b = fit_gmm(pts, opt).mixture;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a.components()[k].mean, b.components()[k].mean);
}

TEST(EmFit, CoarseToFineIsCloseToTheReferenceKeepsKAndIsDeterministic) {
  const auto pts = tunnel_points(4);  // 160x120
  EmOptions opt;
  opt.components = 30;
  const FitResult ref = fit_gmm_reference(pts, opt);
  opt.target_cells = 4000;
  opt.coarse_cells = 1000;
  opt.coarse_iterations = 10;
  const FitResult a = fit_gmm(pts, opt);
  const FitResult b = fit_gmm(pts, opt);
  EXPECT_GT(a.iterations, opt.coarse_iterations);  // it went on to the fine level
  EXPECT_EQ(a.mixture.size(), 30u);
  EXPECT_TRUE(a.mixture.validate().empty()) << a.mixture.validate();
  const double ll = a.mixture.mean_log_likelihood(pts);
  const double ref_ll = ref.mixture.mean_log_likelihood(pts);
  EXPECT_GT(ll, ref_ll - 0.1) << "coarse-to-fine " << ll << " reference " << ref_ll;
  ASSERT_EQ(a.mixture.size(), b.mixture.size());
  for (std::size_t k = 0; k < a.mixture.size(); ++k) {
    EXPECT_EQ(a.mixture.components()[k].mean, b.mixture.components()[k].mean);
    EXPECT_EQ(a.mixture.components()[k].cov, b.mixture.components()[k].cov);
  }
}

TEST(EmFit, IterationCapOfTheRobotsStillGetsCloseToTheReference) {
  const auto pts = tunnel_points(4);
  EmOptions opt;
  opt.components = 30;
  const FitResult ref = fit_gmm_reference(pts, opt);
  opt.max_iterations = 30;  // deploy/missions: gmm.max_iterations
  const FitResult fast = fit_gmm(pts, opt);
  EXPECT_LE(fast.iterations, 30);
  EXPECT_EQ(fast.mixture.size(), 30u);
  EXPECT_GT(fast.mixture.mean_log_likelihood(pts), ref.mixture.mean_log_likelihood(pts) - 0.1);
}

}  // namespace
}  // namespace speleo::gmm
