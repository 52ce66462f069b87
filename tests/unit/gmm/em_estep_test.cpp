#include "speleo/gmm/detail/em_estep.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "speleo/gmm/detail/point_cells.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::gmm::detail {
namespace {

struct Fixture {
  sensors::PointCloud points;
  GaussianMixture model;  ///< in the cells' (centred) frame
  PointCells cells;
};

/// A tunnel frame, one cell per point, and a model fitted to it (means shifted into the cells' frame).
Fixture make_fixture() {
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect().decimated(8));
  Fixture f;
  f.points = camera.to_points(sensors::SyntheticTunnel().render(camera));
  EmOptions opt;
  opt.components = 20;
  f.model = fit_gmm(f.points, opt).mixture;
  f.cells = aggregate_points(f.points, 0);
  for (auto& g : f.model.components()) g.mean -= f.cells.origin.cast<float>();
  return f;
}

TEST(GroupedEStep, LikelihoodWithUnlimitedReachEqualsTheExactMixtureLikelihood) {
  const Fixture f = make_fixture();
  ComponentsSoa cs;
  cs.assign(f.model.components(), 1e4f);  // every component is a candidate of every group
  GroupedEStep estep;
  estep.set_assignment(std::vector<std::uint32_t>(f.cells.size(), 0));
  MomentSums sums;
  const EStepResult e = estep.run(f.cells, cs, 30.0f, sums);
  sensors::PointCloud centred;
  for (std::size_t i = 0; i < f.cells.size(); ++i)
    centred.emplace_back(f.cells.mx[i], f.cells.my[i], f.cells.mz[i]);
  EXPECT_NEAR(e.log_likelihood, f.model.mean_log_likelihood(centred), 1e-4);
  EXPECT_EQ(e.pairs, f.cells.size() * f.model.size());
}

TEST(GroupedEStep, MomentSumsMatchANaiveDoublePrecisionEStep) {
  const Fixture f = make_fixture();
  ComponentsSoa cs;
  cs.assign(f.model.components(), 1e4f);
  GroupedEStep estep;
  estep.set_assignment(std::vector<std::uint32_t>(f.cells.size(), 0));
  MomentSums sums;
  (void)estep.run(f.cells, cs, 30.0f, sums);
  // Oracle: exact responsibilities in double, first and zeroth moments per component.
  const std::size_t k = f.model.size();
  std::vector<double> n(k, 0.0);
  std::vector<Eigen::Vector3d> d(k, Eigen::Vector3d::Zero());
  std::vector<GaussianEvaluator> ev;
  for (const auto& g : f.model.components()) ev.emplace_back(g);
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const Eigen::Vector3d x(f.cells.mx[i], f.cells.my[i], f.cells.mz[i]);
    std::vector<double> lw(k);
    double best = -1e300;
    for (std::size_t j = 0; j < k; ++j) best = std::max(best, lw[j] = ev[j].log_weighted_density(x));
    double sum = 0.0;
    for (double& v : lw) sum += (v = std::exp(v - best));
    for (std::size_t j = 0; j < k; ++j) {
      n[j] += lw[j] / sum;
      d[j] += lw[j] / sum * (x - ev[j].mean);
    }
  }
  for (std::size_t j = 0; j < k; ++j) {
    EXPECT_NEAR(sums.n[j], n[j], 1e-3 * std::max(1.0, n[j])) << "component " << j;
    EXPECT_NEAR(sums.dx[j], d[j].x(), 1e-3 * std::max(1.0, n[j])) << "component " << j;
    EXPECT_NEAR(sums.dz[j], d[j].z(), 1e-3 * std::max(1.0, n[j])) << "component " << j;
  }
}

TEST(GroupedEStep, DefaultReachLosesAlmostNoLikelihood) {
  const Fixture f = make_fixture();
  ComponentsSoa all, near;
  all.assign(f.model.components(), 1e4f);
  near.assign(f.model.components(), static_cast<float>(EmOptions{}.reach_sigmas));
  GroupedEStep a, b;
  // Start both from the exact best component of each cell, as after a previous E-step.
  a.set_assignment(std::vector<std::uint32_t>(f.cells.size(), 0));
  MomentSums sums;
  (void)a.run(f.cells, all, 30.0f, sums);
  b.set_assignment(a.assignment());
  const double exact = a.run(f.cells, all, 30.0f, sums).log_likelihood;
  const EStepResult pruned = b.run(f.cells, near, 30.0f, sums);
  EXPECT_LT(pruned.pairs, f.cells.size() * f.model.size());
  EXPECT_NEAR(pruned.log_likelihood, exact, 0.02);
  EXPECT_LE(pruned.log_likelihood, exact + 1e-4);  // fewer terms can only lower a log-sum-exp
}

TEST(PointCells, AggregationKeepsCountMeanAndScatterOfEveryPoint) {
  std::mt19937_64 rng(4);
  std::normal_distribution<float> n(0.0f, 1.0f);
  sensors::PointCloud pts;
  for (int i = 0; i < 20000; ++i) pts.emplace_back(n(rng), 0.5f * n(rng), 3.0f + 0.1f * n(rng));
  const PointCells cells = aggregate_points(pts, 500);
  EXPECT_NEAR(cells.total_points(), 20000.0, 1e-6);
  EXPECT_LT(cells.size(), 1000u);
  // Pooled mean and covariance from the cells equal those of the points (law of total covariance).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), pm = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cells.size(); ++i)
    mean += cells.n[i] * Eigen::Vector3d(cells.mx[i], cells.my[i], cells.mz[i]);
  mean /= cells.total_points();
  for (const auto& p : pts) pm += p.cast<double>() - cells.origin;
  pm /= static_cast<double>(pts.size());
  EXPECT_LT((mean - pm).norm(), 1e-4);
  double var_x = 0.0, pvar_x = 0.0;
  for (std::size_t i = 0; i < cells.size(); ++i)
    var_x += cells.n[i] * (cells.sxx[i] + std::pow(cells.mx[i] - mean.x(), 2));
  var_x /= cells.total_points();
  for (const auto& p : pts) pvar_x += std::pow(p.x() - cells.origin.x() - pm.x(), 2);
  pvar_x /= static_cast<double>(pts.size());
  EXPECT_NEAR(var_x, pvar_x, 1e-3 * pvar_x);
}

TEST(GroupedEStep, SmallPaddedBlocksGiveTheExactLikelihoodAndTheBruteForceBestComponent) {
  const Fixture f = make_fixture();
  ComponentsSoa cs;
  cs.assign(f.model.components(), 1e4f);
  GroupedEStep estep;
  estep.set_block_cells(5);  // blocks of 5 cells padded to 8: padding must add nothing
  estep.set_assignment(std::vector<std::uint32_t>(f.cells.size(), 0));
  MomentSums sums;
  (void)estep.run(f.cells, cs, 30.0f, sums);
  estep.set_assignment(estep.assignment());  // lay out again, now in many groups
  const EStepResult e = estep.run(f.cells, cs, 30.0f, sums);
  sensors::PointCloud centred;
  for (std::size_t i = 0; i < f.cells.size(); ++i)
    centred.emplace_back(f.cells.mx[i], f.cells.my[i], f.cells.mz[i]);
  EXPECT_NEAR(e.log_likelihood, f.model.mean_log_likelihood(centred), 1e-4);
  EXPECT_EQ(e.pairs, f.cells.size() * f.model.size());
  std::vector<GaussianEvaluator> ev;
  for (const auto& g : f.model.components()) ev.emplace_back(g);
  double n_total = 0.0;
  std::size_t agree = 0;
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const Eigen::Vector3d x(f.cells.mx[i], f.cells.my[i], f.cells.mz[i]);
    std::size_t best = 0;
    for (std::size_t j = 1; j < ev.size(); ++j) {
      if (ev[j].log_weighted_density(x) > ev[best].log_weighted_density(x)) best = j;
    }
    agree += estep.assignment()[i] == best;
  }
  for (double v : sums.n) n_total += v;
  EXPECT_NEAR(n_total, static_cast<double>(f.cells.size()), 1e-3 * static_cast<double>(f.cells.size()));
  // Ties within float rounding may differ; anything more is a layout bug.
  EXPECT_GE(static_cast<double>(agree), 0.999 * static_cast<double>(f.cells.size()));
}

TEST(PointCells, CoarseningMergesTheFineCellsExactly) {
  std::mt19937_64 rng(9);
  std::normal_distribution<float> n(0.0f, 1.0f);
  sensors::PointCloud pts;
  for (int i = 0; i < 20000; ++i) pts.emplace_back(n(rng), 0.5f * n(rng), 3.0f + 0.1f * n(rng));
  CellAggregator aggregator;
  const PointCells fine = aggregator.aggregate(pts, 2000);  // a copy: coarsen() keeps its own storage
  std::vector<std::uint32_t> parent;
  const PointCells& coarse = aggregator.coarsen(400, parent);
  ASSERT_EQ(parent.size(), fine.size());
  EXPECT_LT(coarse.size(), fine.size() / 2);
  EXPECT_GT(coarse.size(), 100u);
  // Brute force: each coarse cell's count, mean and pooled x variance from the fine cells mapped to it.
  std::vector<double> cnt(coarse.size(), 0.0), sx(coarse.size(), 0.0), sxx(coarse.size(), 0.0);
  for (std::size_t i = 0; i < fine.size(); ++i) {
    ASSERT_LT(parent[i], coarse.size());
    cnt[parent[i]] += fine.n[i];
    sx[parent[i]] += fine.n[i] * fine.mx[i];
    sxx[parent[i]] += fine.n[i] * (fine.sxx[i] + double(fine.mx[i]) * fine.mx[i]);
  }
  for (std::size_t j = 0; j < coarse.size(); ++j) {
    ASSERT_GT(cnt[j], 0.0) << "coarse cell " << j << " has no fine cell";
    EXPECT_NEAR(coarse.n[j], cnt[j], 1e-6);
    const double mean = sx[j] / cnt[j];
    EXPECT_NEAR(coarse.mx[j], mean, 1e-5);
    EXPECT_NEAR(coarse.sxx[j], sxx[j] / cnt[j] - mean * mean, 1e-4);
  }
}

}  // namespace
}  // namespace speleo::gmm::detail
