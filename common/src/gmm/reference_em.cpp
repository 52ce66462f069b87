#include "speleo/gmm/reference_em.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "speleo/gmm/detail/em_common.hpp"

namespace speleo::gmm {
namespace {

std::vector<Gaussian> initial_components(const std::vector<Eigen::Vector3d>& pts,
                                         const std::vector<Eigen::Vector3d>& centres, double reg) {
  std::vector<detail::Moments> moments(centres.size());
  for (const auto& x : pts) {
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < centres.size(); ++k) {
      const double d = (x - centres[k]).squaredNorm();
      if (d < best_d) best_d = d, best = k;
    }
    moments[best].add(1.0, x);
  }
  std::vector<Gaussian> out;
  for (const auto& m : moments) {
    Gaussian g;
    if (m.n >= 1.0 && detail::gaussian_from_moments(m, static_cast<double>(pts.size()), reg, g))
      out.push_back(g);
  }
  return out;
}

}  // namespace

FitResult fit_gmm_reference(const sensors::PointCloud& points, const EmOptions& options) {
  detail::check_fit_input(points, options);
  // Centre the cloud so that second moments do not cancel catastrophically far from the origin.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p.cast<double>();
  centre /= static_cast<double>(points.size());
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.push_back(p.cast<double>() - centre);

  std::mt19937_64 rng(options.seed);
  std::vector<Gaussian> comps =
      initial_components(pts, detail::kmeans_plus_plus(pts, options.components, options.seeding_trials, rng),
                         options.covariance_regularisation);

  FitResult result;
  result.points_used = pts.size();
  result.cells = pts.size();
  const double total = static_cast<double>(pts.size());
  double previous = -std::numeric_limits<double>::infinity();
  std::vector<double> log_terms;
  int small_steps = 0;
  for (int it = 0; it < options.max_iterations; ++it) {
    std::vector<GaussianEvaluator> evals;
    for (const auto& g : comps) evals.emplace_back(g);
    std::vector<detail::Moments> moments(comps.size());
    log_terms.resize(comps.size());
    double ll = 0.0;
    for (const auto& x : pts) {  // E-step: every point against every component
      double best = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < evals.size(); ++k) {
        log_terms[k] = evals[k].log_weighted_density(x);
        best = std::max(best, log_terms[k]);
      }
      double sum = 0.0;
      for (double& t : log_terms) sum += (t = std::exp(t - best));
      ll += best + std::log(sum);
      for (std::size_t k = 0; k < evals.size(); ++k) moments[k].add(log_terms[k] / sum, x);
    }
    ll /= total;
    result.iterations = it + 1;
    result.fit_log_likelihood = ll;
    std::vector<Gaussian> next;  // M-step; collapsed components are dropped
    for (const auto& m : moments) {
      Gaussian g;
      if (m.n >= options.min_component_points &&
          detail::gaussian_from_moments(m, total, options.covariance_regularisation, g)) {
        next.push_back(g);
      }
    }
    comps = std::move(next);
    // The same rule as the fast fitter: two consecutive small gains.
    small_steps = ll - previous < options.tolerance ? small_steps + 1 : 0;
    if (small_steps >= 2) {
      result.converged = true;
      break;
    }
    previous = ll;
  }
  for (auto& g : comps) g.mean += centre.cast<float>();
  result.dropped = options.components - static_cast<int>(comps.size());
  result.mixture = GaussianMixture(std::move(comps), static_cast<std::uint32_t>(points.size()));
  result.mixture.normalise_weights();
  return result;
}

}  // namespace speleo::gmm
