#include "speleo/planning/csqmi.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::planning {
namespace {

double normal(double x, double mean, double sigma) {
  const double u = (x - mean) / sigma;
  return std::exp(-0.5 * u * u) / (sigma * std::sqrt(2.0 * M_PI));
}

/// The definition itself: every map of the beam's cells enumerated, the three integrals over z by
/// composite Simpson quadrature (no Gaussian-product identity).
double csqmi_by_enumeration(const BeamCells& beam, double sigma) {
  const std::size_t n = beam.probability.size();
  std::vector<double> pm, mean;
  for (std::uint32_t m = 0; m < (1u << n); ++m) {
    double p = 1.0;
    double first = beam.end_distance;
    bool hit = false;
    for (std::size_t k = 0; k < n; ++k) {
      const bool occ = (m >> k) & 1u;
      p *= occ ? beam.probability[k] : 1.0 - beam.probability[k];
      if (occ && !hit) {
        first = beam.distance[k];
        hit = true;
      }
    }
    pm.push_back(p);
    mean.push_back(first);
  }
  double sum_p2 = 0.0;
  for (double p : pm) sum_p2 += p * p;
  const double z0 = beam.distance.front() - 10.0 * sigma, z1 = beam.end_distance + 10.0 * sigma;
  const int steps = 20000;
  const double h = (z1 - z0) / steps;
  double t1 = 0.0, t2 = 0.0, t3 = 0.0;
  for (int s = 0; s <= steps; ++s) {
    const double z = z0 + s * h;
    const double wgt = (s == 0 || s == steps) ? 1.0 : (s % 2 ? 4.0 : 2.0);
    double pz = 0.0;
    for (std::size_t m = 0; m < pm.size(); ++m) pz += pm[m] * normal(z, mean[m], sigma);
    double a = 0.0, c = 0.0;
    for (std::size_t m = 0; m < pm.size(); ++m) {
      const double pmz = pm[m] * normal(z, mean[m], sigma);
      a += pmz * pmz;
      c += pmz * pm[m] * pz;
    }
    t1 += wgt * a;
    t2 += wgt * sum_p2 * pz * pz;
    t3 += wgt * c;
  }
  return std::log(t1 * h / 3.0) + std::log(t2 * h / 3.0) - 2.0 * std::log(t3 * h / 3.0);
}

/// A random beam: spacings as voxel chords (3..17 cm), probabilities mixing unknown, saturated-like and
/// random values, now and then a certain cell.
BeamCells random_beam(std::mt19937& rng, std::size_t n, bool certain_cells) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  BeamCells b;
  double d = 0.1 + 0.1 * u(rng);
  for (std::size_t i = 0; i < n; ++i) {
    b.distance.push_back(d);
    const double x = u(rng);
    double p = x < 0.3 ? 0.5 : (x < 0.5 ? 0.12 : (x < 0.6 ? 0.97 : u(rng)));
    if (certain_cells && x > 0.95) p = u(rng) < 0.5 ? 0.0 : 1.0;
    b.probability.push_back(p);
    d += 0.03 + 0.14 * u(rng);
  }
  b.end_distance = d;
  return b;
}

TEST(Csqmi, ReferenceMatchesTheDefinitionByEnumeration) {
  std::mt19937 rng(1);
  for (double sigma : {0.03, 0.05, 0.12}) {
    for (std::size_t n : {1u, 2u, 4u, 7u}) {
      const BeamCells b = random_beam(rng, n, false);
      const double ref = csqmi_beam_reference(b, sigma);
      const double direct = csqmi_by_enumeration(b, sigma);
      EXPECT_NEAR(ref, direct, 1e-6 * std::max(1.0, std::abs(direct))) << "sigma " << sigma << " n " << n;
      EXPECT_GE(ref, -1e-12);  // Cauchy-Schwarz: never negative
    }
  }
}

TEST(Csqmi, FastFormWithoutTruncationEqualsTheReference) {
  std::mt19937 rng(2);
  CsqmiBeam fast(0.05, 0.0);
  EXPECT_FALSE(fast.truncated());
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t n = 1 + trial % 40;
    const BeamCells b = random_beam(rng, n, trial % 3 == 0);
    const double ref = csqmi_beam_reference(b, 0.05);
    ASSERT_TRUE(std::isfinite(ref));
    EXPECT_NEAR(fast.evaluate(b.probability, b.distance, b.end_distance), ref, 1e-9 * std::max(1.0, ref))
        << "trial " << trial;
  }
}

TEST(Csqmi, TruncatedFormStaysCloseToTheReference) {
  std::mt19937 rng(3);
  double worst = 0.0, total = 0.0;
  for (double k : {3.0, 4.0}) {
    CsqmiBeam fast(0.05, k);
    ASSERT_TRUE(fast.truncated());
    for (int trial = 0; trial < 300; ++trial) {
      const BeamCells b = random_beam(rng, 1 + trial % 60, trial % 4 == 0);
      const double ref = csqmi_beam_reference(b, 0.05);
      const double got = fast.evaluate(b.probability, b.distance, b.end_distance);
      const double err = std::abs(got - ref) / std::max(0.05, ref);
      worst = std::max(worst, err);
      total += ref;
      // A dropped pair weighs at most exp(-k^2 / 2) of a kept one (1.1 % at k = 3, 0.03 % at k = 4); the
      // error stays within twice that.
      EXPECT_LE(err, 2.0 * std::exp(-0.5 * k * k)) << "k " << k << " trial " << trial << " ref " << ref;
    }
  }
  EXPECT_GT(total, 10.0);  // the beams carried information
}

TEST(Csqmi, FullyKnownBeamsCarryNoInformation) {
  for (CsqmiBeam fast : {CsqmiBeam(0.05, 0.0), CsqmiBeam(0.05, 3.0)}) {
    BeamCells b;
    for (int i = 0; i < 30; ++i) {
      b.distance.push_back(0.05 + 0.1 * i);
      b.probability.push_back(i == 17 ? 1.0 : 0.0);
    }
    b.end_distance = 3.0;
    EXPECT_NEAR(csqmi_beam_reference(b, 0.05), 0.0, 1e-12);
    EXPECT_NEAR(fast.evaluate(b.probability, b.distance, b.end_distance), 0.0, 1e-12);
    for (double& p : b.probability) p = 0.0;  // all free: the no-return reading is certain
    EXPECT_NEAR(fast.evaluate(b.probability, b.distance, b.end_distance), 0.0, 1e-12);
  }
}

TEST(Csqmi, OneUncertainCellInformsMostWhenUnknown) {
  // Known free cells and one uncertain cell: a binary event read at two distinct ranges, whose CSQMI is
  // symmetric in p and 1 - p and largest at p = 0.5.
  CsqmiBeam fast(0.05, 3.0);
  BeamCells b;
  for (int i = 0; i < 30; ++i) b.distance.push_back(0.05 + 0.1 * i);
  b.end_distance = 3.0;
  const auto info = [&](double p) {
    b.probability.assign(30, 0.0);
    b.probability[12] = p;
    const double got = fast.evaluate(b.probability, b.distance, b.end_distance);
    EXPECT_NEAR(got, csqmi_beam_reference(b, 0.05), 1e-9);
    return got;
  };
  EXPECT_GT(info(0.5), info(0.3));
  EXPECT_GT(info(0.3), info(0.12));
  EXPECT_GT(info(0.12), 0.0);
  EXPECT_NEAR(info(0.3), info(0.7), 1e-12);
  EXPECT_NEAR(info(0.0), 0.0, 1e-12);
  EXPECT_NEAR(info(1.0), 0.0, 1e-12);
}

TEST(Csqmi, UnknownSpaceBehindAKnownCorridorInformsBehindAWallNothing) {
  CsqmiBeam fast(0.05, 3.0);
  BeamCells b;
  for (int i = 0; i < 30; ++i) b.distance.push_back(0.05 + 0.1 * i);
  b.end_distance = 3.0;
  b.probability.assign(30, 0.5);
  for (int i = 0; i < 10; ++i) b.probability[i] = 0.0;
  const double behind_corridor = fast.evaluate(b.probability, b.distance, b.end_distance);
  EXPECT_GT(behind_corridor, 0.5);
  EXPECT_NEAR(behind_corridor, csqmi_beam_reference(b, 0.05), 1e-4);
  b.probability[9] = 1.0;
  EXPECT_NEAR(fast.evaluate(b.probability, b.distance, b.end_distance), 0.0, 1e-12);
}

}  // namespace
}  // namespace speleo::planning
