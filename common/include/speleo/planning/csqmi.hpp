#pragma once
/// @file csqmi.hpp
/// @brief Cauchy–Schwarz quadratic mutual information (CSQMI) between one depth beam and the cells it
/// crosses, after Charrow et al., "Information-theoretic planning with trajectory optimization for dense 3D
/// mapping" (ICRA 2015) and "Information-theoretic mapping using Cauchy-Schwarz quadratic mutual
/// information" (ICRA 2015).
///
/// The beam crosses cells 1..n at distances d_1 < ... < d_n with occupancy probabilities o_i (independent).
/// Event e_i (i >= 1): cells 1..i-1 empty, cell i occupied, so the range reading is z ~ N(d_i, sigma^2);
/// e_0: all n empty, z ~ N(d_0, sigma^2) with d_0 the beam's end (no return, the max-range reading).
///   p(e_i) = o_i prod_{k<i} (1 - o_k),   p(e_0) = prod_k (1 - o_k)
///   w_i = sum over the maps m with event e_i of p(m)^2
///       = prod_{k<i} (1 - o_k)^2 * o_i^2 * prod_{k>i} (o_k^2 + (1 - o_k)^2),   w_0 = prod_k (1 - o_k)^2
/// and with G(x) = N(x; 0, 2 sigma^2) (the integral of two N(., sigma^2) densities a distance x apart):
///   I_CS = log( G(0) sum_i w_i )
///        + log( prod_k (o_k^2 + (1 - o_k)^2) * sum_i sum_j p(e_i) p(e_j) G(d_i - d_j) )
///        - 2 log( sum_i sum_j w_i p(e_j) G(d_i - d_j) )
/// which is log int sum_m p(m,z)^2 dz + log int sum_m p(m)^2 p(z)^2 dz - 2 log int sum_m p(m,z) p(m) p(z) dz.
///
/// Fast form. The product P = prod_k (o_k^2 + (1 - o_k)^2) = sum_i w_i appears once in each term and
/// cancels, as does G's normalisation: with w'_i = w_i / P and g(x) = exp(-x^2 / (4 sigma^2)),
///   I_CS = log( sum_i sum_j p(e_i) p(e_j) g(d_i - d_j) ) - 2 log( sum_i sum_j w'_i p(e_j) g(d_i - d_j) ),
/// both sums over the n + 1 events. Truncation: only pairs with |d_i - d_j| <= k sqrt(2) sigma (k
/// `truncation_sigmas`, about the G's standard deviation) enter the sums, which makes a beam O(n k sigma /
/// spacing) instead of O(n^2).

#include <span>
#include <vector>

namespace speleo::planning {

/// One beam's cells: distances from the sensor (ascending) and occupancy probabilities in [0, 1].
struct BeamCells {
  std::vector<double> distance;
  std::vector<double> probability;
  double end_distance = 0.0;  ///< where the no-return reading lies (the beam's length)
};

/// The formula above evaluated directly, every term and the full double sums, in double precision
/// (the reference). Terms that underflow make it fail (NaN) rather than guess: use it on short beams.
[[nodiscard]] double csqmi_beam_reference(const BeamCells& beam, double sigma);

/// @brief The fast form. Sums restricted to pairs with |d_i - d_j| <= truncation_sigmas * sqrt(2) sigma
/// (truncation_sigmas <= 0: the full double sums), g read from a table of 1/50 sigma steps with linear
/// interpolation when truncated (relative error below 1e-4), computed exactly otherwise.
class CsqmiBeam {
 public:
  /// @throws std::invalid_argument when sigma is not finite and > 0 or truncation_sigmas is not finite.
  CsqmiBeam(double sigma, double truncation_sigmas);

  /// CSQMI (nats) of cells with probabilities @p p at distances @p d (ascending, same length), no return at
  /// @p end_distance (>= the last distance).
  [[nodiscard]] double evaluate(std::span<const double> p, std::span<const double> d, double end_distance);

  [[nodiscard]] double sigma() const { return sigma_; }
  [[nodiscard]] bool truncated() const { return !table_.empty(); }
  /// Pair distance beyond which terms are dropped (infinity when not truncated).
  [[nodiscard]] double cutoff() const { return cutoff_; }

 private:
  [[nodiscard]] double g(double dx) const;
  double sigma_;
  double cutoff_;
  double inv_table_step_ = 0.0;
  std::vector<double> table_;    // g(k * table_step), k = 0..; empty when not truncated
  std::vector<double> pe_, wp_;  // scratch
};

}  // namespace speleo::planning
