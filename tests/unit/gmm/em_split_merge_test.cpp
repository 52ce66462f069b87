#include "speleo/gmm/detail/em_split_merge.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "speleo/gmm/detail/point_cells.hpp"
#include "speleo/gmm/em_fit.hpp"

namespace speleo::gmm::detail {
namespace {

/// @p n points of an axis-aligned Gaussian blob at @p centre with standard deviations @p sigma.
void add_blob(sensors::PointCloud& out, const Eigen::Vector3f& centre, const Eigen::Vector3f& sigma, int n,
              std::mt19937_64& rng) {
  std::normal_distribution<float> z(0.0f, 1.0f);
  for (int i = 0; i < n; ++i)
    out.push_back(centre + Eigen::Vector3f(z(rng), z(rng), z(rng)).cwiseProduct(sigma));
}

/// Brute force: sum over the points of log(n/N N(x; mu, S + reg I)), mu and S their ML mean and covariance.
double brute_force_classification_ll(const std::vector<Eigen::Vector3d>& pts, double total, double reg) {
  const double n = static_cast<double>(pts.size());
  Eigen::Vector3d mu = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mu += p / n;
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) s += (p - mu) * (p - mu).transpose() / n;
  const Eigen::Matrix3d sigma = s + reg * Eigen::Matrix3d::Identity();
  const Eigen::LLT<Eigen::Matrix3d> llt(sigma);
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  double sum = 0.0;
  for (const auto& p : pts) {
    const Eigen::Vector3d d = p - mu;
    const double maha = d.dot(llt.solve(d));
    sum += std::log(n / total) - 0.5 * (3.0 * std::log(2.0 * std::numbers::pi) + log_det + maha);
  }
  return sum;
}

TEST(SplitMerge, ClassificationLikelihoodFromMomentsEqualsTheSumOverPoints) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> z(0.0, 1.0);
  for (const double reg : {0.0, 1e-5, 1e-2}) {
    std::vector<Eigen::Vector3d> pts;
    Moments m;
    for (int i = 0; i < 300; ++i) {
      pts.emplace_back(1.0 + 0.5 * z(rng), -2.0 + 0.1 * z(rng) + 0.3 * pts.size() * 1e-3, 0.02 * z(rng));
      m.add(1.0, pts.back());
    }
    const double want = brute_force_classification_ll(pts, 1000.0, reg);
    EXPECT_NEAR(classification_log_likelihood(m, 1000.0, reg), want, 1e-7 * std::abs(want)) << "reg " << reg;
  }
  Moments empty;
  EXPECT_EQ(classification_log_likelihood(empty, 10.0, 1e-5), 0.0);
  Moments flat;  // every point the same: singular without regularisation
  for (int i = 0; i < 5; ++i) flat.add(1.0, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(classification_log_likelihood(flat, 10.0, 0.0), -std::numeric_limits<double>::infinity());
}

// Three blobs, four components: component 0 straddles blobs A and B, components 1 and 2 share blob C,
// component 3 sits on nothing new (it shares C too, closer). The only sensible move: split 0, merge two of
// C's components.
TEST(SplitMerge, SplitsTheComponentOverTwoBlobsAndMergesTwoThatShareOne) {
  std::mt19937_64 rng(11);
  sensors::PointCloud pts;
  const Eigen::Vector3f a(-4, 0, 0), b(4, 0, 0), c(0, 6, 0), s(0.3f, 0.3f, 0.3f);
  add_blob(pts, a, s, 400, rng);
  add_blob(pts, b, s, 400, rng);
  add_blob(pts, c, s, 400, rng);
  const PointCells cells = aggregate_points(pts, 0);  // one cell per point, centred coordinates
  const Eigen::Vector3f o = cells.origin.cast<float>();
  std::vector<Gaussian> comps(3);
  comps[0].weight = 2.0f / 3.0f;
  comps[0].mean = (a + b) / 2 - o;
  comps[0].cov = Eigen::Vector3f(16.0f, 0.09f, 0.09f).asDiagonal();
  for (int j = 1; j < 3; ++j) {
    comps[j].weight = 1.0f / 6.0f;
    comps[j].mean = c - o + Eigen::Vector3f(j == 1 ? -0.15f : 0.15f, 0, 0);
    comps[j].cov = Eigen::Vector3f(0.05f, 0.09f, 0.09f).asDiagonal();
  }
  std::vector<std::uint32_t> assignment(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    assignment[i] = i < 800 ? 0u : (cells.mx[i] + o.x() < c.x() ? 1u : 2u);
  }
  SplitMergeOptions opt;
  const std::vector<SplitMergeMove> moves = plan_split_merge(cells, assignment, comps, opt);
  ASSERT_EQ(moves.size(), 1u);  // three components: one move uses them all
  const SplitMergeMove& m = moves[0];
  EXPECT_EQ(m.split, 0u);
  EXPECT_EQ(std::min(m.merge_into, m.merge_from), 1u);
  EXPECT_EQ(std::max(m.merge_into, m.merge_from), 2u);
  EXPECT_GT(m.split_gain, m.merge_cost);
  // The children are the blobs: means at A and B (centred frame), half the split's points each.
  const Eigen::Vector3f c0 = m.child[0].mean + o, c1 = m.child[1].mean + o;
  EXPECT_LT(std::min((c0 - a).norm(), (c0 - b).norm()), 0.1f);
  EXPECT_LT(std::min((c1 - a).norm(), (c1 - b).norm()), 0.1f);
  EXPECT_GT((c0 - c1).norm(), 7.0f);
  EXPECT_NEAR(m.child[0].weight + m.child[1].weight, 1.0f, 1e-5f);

  std::vector<Gaussian> after = comps;
  apply_split_merge(moves, after);
  ASSERT_EQ(after.size(), comps.size());
  double w = 0.0;
  for (const Gaussian& g : after) w += g.weight;
  EXPECT_NEAR(w, 1.0, 1e-6);
  // The merged pair: the moment-matched Gaussian of the two (closed form of the pooled mixture).
  const Gaussian& merged = after[m.merge_into];
  const Gaussian &g1 = comps[1], &g2 = comps[2];
  const float w12 = g1.weight + g2.weight;
  const Eigen::Vector3f mu = (g1.weight * g1.mean + g2.weight * g2.mean) / w12;
  const Eigen::Matrix3f cov = (g1.weight * (g1.cov + (g1.mean - mu) * (g1.mean - mu).transpose()) +
                               g2.weight * (g2.cov + (g2.mean - mu) * (g2.mean - mu).transpose())) /
                              w12;
  EXPECT_NEAR(merged.weight, w12, 1e-6f);
  EXPECT_LT((merged.mean - mu).norm(), 1e-5f);
  EXPECT_LT((merged.cov - cov).norm(), 1e-5f);
  EXPECT_NEAR(after[m.split].weight + after[m.merge_from].weight, comps[0].weight, 1e-6f);
}

TEST(SplitMerge, NothingToGainNoMove) {
  std::mt19937_64 rng(5);
  sensors::PointCloud pts;
  const Eigen::Vector3f s(0.3f, 0.3f, 0.3f);
  const Eigen::Vector3f centres[3] = {{-4, 0, 0}, {4, 0, 0}, {0, 6, 0}};
  for (const auto& c : centres) add_blob(pts, c, s, 300, rng);
  const PointCells cells = aggregate_points(pts, 0);
  std::vector<Gaussian> comps(3);
  std::vector<std::uint32_t> assignment(cells.size());
  for (int j = 0; j < 3; ++j) {
    comps[j].weight = 1.0f / 3.0f;
    comps[j].mean = centres[j] - cells.origin.cast<float>();
    comps[j].cov = Eigen::Vector3f(0.09f, 0.09f, 0.09f).asDiagonal();
  }
  for (std::size_t i = 0; i < cells.size(); ++i) assignment[i] = static_cast<std::uint32_t>(i / 300);
  EXPECT_TRUE(plan_split_merge(cells, assignment, comps, SplitMergeOptions{}).empty());
}

// Whole fits: twelve separated blobs, K = 12, exact EM (one cell per point). The oracle is the mixture of
// the blobs' own moments. k-means++ seeding sometimes puts two centres in one blob and none in another, and
// EM cannot leave that optimum; with split-and-merge moves every seed must reach the oracle's likelihood,
// and on the seeds that plain EM leaves stuck it must be strictly better.
TEST(SplitMerge, FitsReachTheBlobsOwnMixtureWhereKMeansPlusPlusSeedingLeavesEmStuck) {
  std::mt19937_64 rng(21);
  sensors::PointCloud pts;
  std::vector<Gaussian> truth;
  constexpr int kBlobs = 12, kPerBlob = 200;
  for (int i = 0; i < kBlobs; ++i) {
    const Eigen::Vector3f c(static_cast<float>(i % 4) * 3.0f, static_cast<float>(i / 4) * 3.0f,
                            static_cast<float>(i % 3) * 0.5f);
    const std::size_t first = pts.size();
    add_blob(pts, c, Eigen::Vector3f(0.25f, 0.2f, 0.15f), kPerBlob, rng);
    Moments m;
    for (std::size_t p = first; p < pts.size(); ++p) m.add(1.0, pts[p].cast<double>());
    Gaussian g;
    ASSERT_TRUE(gaussian_from_moments(m, kBlobs * kPerBlob, 1e-5, g));
    truth.push_back(g);
  }
  const double oracle = GaussianMixture(truth, pts.size()).mean_log_likelihood(pts);
  int stuck = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    EmOptions plain;
    plain.components = kBlobs;
    plain.target_cells = 0;
    plain.seed = seed;
    plain.max_iterations = 100;
    plain.seeding_trials = 1;  // plain k-means++, no Lloyd: the seeding that lands badly often enough
    plain.kmeans_iterations = 0;
    plain.split_merge_moves = 0;
    EmOptions moves = plain;
    moves.split_merge_moves = 2;
    const FitResult without = fit_gmm(pts, plain);
    const FitResult with = fit_gmm(pts, moves);
    const double ll_without = without.mixture.mean_log_likelihood(pts);
    const double ll_with = with.mixture.mean_log_likelihood(pts);
    EXPECT_GT(ll_with, oracle - 0.01) << "seed " << seed << ": " << with.split_merge_moves << " moves";
    if (ll_without < oracle - 0.05) {
      ++stuck;
      EXPECT_GT(with.split_merge_moves, 0) << "seed " << seed;
      EXPECT_GT(ll_with, ll_without + 0.04) << "seed " << seed;
    }
  }
  // The test means something only if plain EM got stuck on some seed.
  EXPECT_GT(stuck, 0) << "no seed left plain EM in a local optimum: the case tests nothing";
}

}  // namespace
}  // namespace speleo::gmm::detail
