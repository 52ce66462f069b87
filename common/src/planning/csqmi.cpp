#include "speleo/planning/csqmi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace speleo::planning {
namespace {

/// N(x; 0, 2 sigma^2).
double gauss2(double x, double sigma) {
  const double var = 2.0 * sigma * sigma;
  return std::exp(-0.5 * x * x / var) / std::sqrt(2.0 * M_PI * var);
}

}  // namespace

double csqmi_beam_reference(const BeamCells& beam, double sigma) {
  const std::size_t n = beam.probability.size();
  // Events 0..n-1: first occupied cell i; event n: no return, at end_distance.
  std::vector<double> pe(n + 1), w(n + 1), d(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    d[i] = i < n ? beam.distance[i] : beam.end_distance;
    double p_event = 1.0, w_event = 1.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double o = beam.probability[k];
      if (k < i) {
        p_event *= 1.0 - o;
        w_event *= (1.0 - o) * (1.0 - o);
      } else if (k == i) {
        p_event *= o;
        w_event *= o * o;
      } else {
        w_event *= o * o + (1.0 - o) * (1.0 - o);
      }
    }
    pe[i] = p_event;
    w[i] = w_event;
  }
  double product = 1.0;
  for (double o : beam.probability) product *= o * o + (1.0 - o) * (1.0 - o);
  double sum_w = 0.0, sum_pp = 0.0, sum_wp = 0.0;
  for (std::size_t i = 0; i <= n; ++i) {
    sum_w += w[i];
    for (std::size_t j = 0; j <= n; ++j) {
      const double g = gauss2(d[i] - d[j], sigma);
      sum_pp += pe[i] * pe[j] * g;
      sum_wp += w[i] * pe[j] * g;
    }
  }
  const double a = gauss2(0.0, sigma) * sum_w;
  const double b = product * sum_pp;
  if (!(a > 0.0 && b > 0.0 && sum_wp > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return std::log(a) + std::log(b) - 2.0 * std::log(sum_wp);
}

CsqmiBeam::CsqmiBeam(double sigma, double truncation_sigmas) : sigma_(sigma) {
  if (!(std::isfinite(sigma) && sigma > 0.0)) {
    throw std::invalid_argument("planning: sigma must be finite and > 0, got " + std::to_string(sigma));
  }
  if (!std::isfinite(truncation_sigmas))
    throw std::invalid_argument("planning: truncation_sigmas must be finite");
  cutoff_ = std::numeric_limits<double>::infinity();
  if (truncation_sigmas > 0.0) {
    cutoff_ = truncation_sigmas * std::sqrt(2.0) * sigma;
    const double step = sigma / 50.0;
    inv_table_step_ = 1.0 / step;
    const std::size_t size = static_cast<std::size_t>(std::ceil(cutoff_ / step)) + 2;
    for (std::size_t k = 0; k < size; ++k)
      table_.push_back(std::exp(-std::pow(k * step, 2) / (4.0 * sigma * sigma)));
  }
}

double CsqmiBeam::g(double dx) const {
  if (table_.empty()) return std::exp(-dx * dx / (4.0 * sigma_ * sigma_));
  const double x = std::abs(dx) * inv_table_step_;
  const std::size_t k = static_cast<std::size_t>(x);
  if (k + 1 >= table_.size()) return 0.0;
  const double f = x - static_cast<double>(k);
  return table_[k] + f * (table_[k + 1] - table_[k]);
}

double CsqmiBeam::evaluate(std::span<const double> p, std::span<const double> d, double end_distance) {
  // Event probabilities p(e_i) and the normalised weights w'_i, stopping after a certainly occupied cell
  // (every later event has probability 0 and weight 0).
  std::size_t n = 0;
  pe_.resize(p.size());
  wp_.resize(p.size());
  double reach = 1.0, reach_w = 1.0;
  for (; n < p.size() && reach > 0.0; ++n) {
    const double o = p[n];
    const double q = o * o + (1.0 - o) * (1.0 - o);
    pe_[n] = o * reach;
    wp_[n] = reach_w * (o * o / q);
    reach *= 1.0 - o;
    reach_w *= (1.0 - o) * (1.0 - o) / q;
  }
  // Both double sums in one pass: acc_i = sum_j p(e_j) g(d_i - d_j) over the window around i.
  double s_pp = 0.0, s_wp = 0.0;
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (d[i] - d[lo] > cutoff_) ++lo;
    if (hi < i) hi = i;
    while (hi + 1 < n && d[hi + 1] - d[i] <= cutoff_) ++hi;
    double acc = 0.0;
    for (std::size_t j = lo; j <= hi; ++j) acc += pe_[j] * g(d[i] - d[j]);
    s_pp += pe_[i] * acc;
    s_wp += wp_[i] * acc;
  }
  // The no-return event (probability `reach`, weight `reach_w`) at end_distance.
  if (reach > 0.0) {
    double cross_p = 0.0, cross_w = 0.0;
    for (std::size_t j = n; j-- > 0;) {
      const double dx = end_distance - d[j];
      if (dx > cutoff_) break;
      const double gj = g(dx);
      cross_p += pe_[j] * gj;
      cross_w += wp_[j] * gj;
    }
    s_pp += 2.0 * reach * cross_p + reach * reach;
    s_wp += reach_w * cross_p + reach * cross_w + reach_w * reach;
  }
  return std::log(s_pp) - 2.0 * std::log(s_wp);
}

}  // namespace speleo::planning
