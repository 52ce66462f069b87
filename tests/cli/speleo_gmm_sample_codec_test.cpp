// speleo-gmm sample, encode and decode, run as a subprocess and checked against closed-form moments,
// the compact form's exact size and a naive likelihood.
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_oracles.hpp"
#include "speleo/io/ply_writer.hpp"
#include "test_env.hpp"

namespace speleo::cli_test {
namespace {

/// Three well separated, anisotropic, correlated components (weights 1/2, 1/4, 1/4).
const char* const kThreeComponents = R"({"support": 1234,
 "pose": [0, 0, 0, 0, 0, 0],
 "components": [
  {"weight": 0.5, "mean": [1.0, -2.0, 3.0], "cov": [0.04, 0.01, 0.0, 0.09, -0.02, 0.25]},
  {"weight": 0.25, "mean": [-1.5, 0.5, 4.0], "cov": [0.25, 0.0, 0.05, 0.01, 0.0, 0.04]},
  {"weight": 0.25, "mean": [0.0, 1.0, 6.5], "cov": [1.0, 0.5, 0.25, 1.0, 0.25, 0.5]}
 ]})";

/// Sample moments against the mixture's closed form, each within 6 standard errors (the errors estimated
/// from the sample itself, so heavy mixture tails are accounted for).
void expect_moments_match(const std::vector<Eigen::Vector3f>& pts, const MapFile& map) {
  const Moments truth = mixture_moments(map);
  const double n = static_cast<double>(pts.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p.cast<double>();
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= n - 1.0;
  Eigen::Matrix3d var_of_products = Eigen::Matrix3d::Zero();  // variance of d_i d_j
  for (const auto& p : pts) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    const Eigen::Matrix3d e = d * d.transpose() - cov;
    var_of_products += e.cwiseProduct(e);
  }
  var_of_products /= n - 1.0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mean[i], truth.mean[i], 6.0 * std::sqrt(truth.cov(i, i) / n)) << "mean[" << i << "]";
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(cov(i, j), truth.cov(i, j), 6.0 * std::sqrt(var_of_products(i, j) / n) + 1e-9)
          << "cov(" << i << "," << j << ")";
    }
  }
}

TEST(SpeleoGmmSample, SamplesOfAHandWrittenMapHaveTheMixturesClosedFormMeanAndCovariance) {
  test::ScratchDir dir;
  test::write_file(dir / "M.json", kThreeComponents);
  const std::size_t n = 200'000;
  const CliRun run = run_gmm({"sample", (dir / "M.json").string(), "--count", std::to_string(n), "--output",
                              (dir / "S.ply").string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  const auto pts = read_ply_vertices(dir / "S.ply");
  ASSERT_EQ(pts.size(), n);
  ASSERT_EQ(count_finite(pts), n);
  expect_moments_match(pts, load_map_checked(dir / "M.json"));
}

TEST(SpeleoGmmSample, SampleWritesExactlyTheRequestedNumberOfVertices) {
  test::ScratchDir dir;
  test::write_file(dir / "M.json", kThreeComponents);
  for (const std::size_t n : {1u, 7u, 1000u}) {
    const auto out = dir / ("S" + std::to_string(n)).append(".ply");
    const CliRun run = run_gmm(
        {"sample", (dir / "M.json").string(), "--count", std::to_string(n), "--output", out.string()});
    ASSERT_EQ(run.exit_code, 0) << run.transcript();
    EXPECT_EQ(read_ply_vertices(out).size(), n);
  }
}

TEST(SpeleoGmmSample, TheSameSeedGivesTheSameFileAndAnotherSeedAnotherOne) {
  test::ScratchDir dir;
  test::write_file(dir / "M.json", kThreeComponents);
  auto sample = [&](const std::string& seed, const std::string& name) {
    const CliRun run = run_gmm({"sample", (dir / "M.json").string(), "--count", "500", "--seed", seed,
                                "--output", (dir / name).string()});
    EXPECT_EQ(run.exit_code, 0) << run.transcript();
    return test::read_file(dir / name);
  };
  const std::string a = sample("42", "a.ply");
  EXPECT_EQ(sample("42", "b.ply"), a);
  EXPECT_NE(sample("43", "c.ply"), a);
}

/// A noisy tunnel section (a ring of radius 1.5 m along z), the way a depth camera would see a cave.
std::vector<Eigen::Vector3f> tunnel(std::size_t n) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<float> angle(0.0f, 6.2831853f), along(1.0f, 5.0f);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const float a = angle(rng), r = 1.5f + noise(rng);
    pts.emplace_back(r * std::cos(a), r * std::sin(a), along(rng));
  }
  return pts;
}

struct FittedTunnel {
  test::ScratchDir dir;
  std::vector<Eigen::Vector3f> cloud = tunnel(8000);
  CliRun fit;
  FittedTunnel() {
    io::write_ply(dir / "tunnel.ply", cloud);
    fit = run_gmm({"fit", (dir / "tunnel.ply").string(), "--components", "30", "--output",
                   (dir / "M.json").string(), "--report", (dir / "R.json").string()});
  }
};

const FittedTunnel& fitted_tunnel() {
  static const FittedTunnel f;
  return f;
}

TEST(SpeleoGmmSample, SamplesOfAFittedMapHaveTheMixturesClosedFormMeanAndCovariance) {
  const FittedTunnel& f = fitted_tunnel();
  ASSERT_EQ(f.fit.exit_code, 0) << f.fit.transcript();
  const std::size_t n = 100'000;
  const auto out = f.dir / "S.ply";
  const CliRun run = run_gmm(
      {"sample", (f.dir / "M.json").string(), "--count", std::to_string(n), "--output", out.string()});
  ASSERT_EQ(run.exit_code, 0) << run.transcript();
  const auto pts = read_ply_vertices(out);
  ASSERT_EQ(pts.size(), n);
  const MapFile map = load_map_checked(f.dir / "M.json");
  expect_moments_match(pts, map);
  // The fit itself: the mixture's moments are close to the cloud's (a ring: mean near the axis).
  const Moments m = mixture_moments(map);
  EXPECT_NEAR(m.mean.x(), 0.0, 0.1);
  EXPECT_NEAR(m.mean.y(), 0.0, 0.1);
  EXPECT_NEAR(m.mean.z(), 3.0, 0.1);
}

TEST(SpeleoGmmCodec, EncodedFileHas68Plus17KBytesAndDecodesToAMapScoringWithinTwoHundredthsOfANat) {
  const FittedTunnel& f = fitted_tunnel();
  ASSERT_EQ(f.fit.exit_code, 0) << f.fit.transcript();
  const MapFile original = load_map_checked(f.dir / "M.json");
  const std::size_t k = original.components.size();
  ASSERT_EQ(k, 30u);
  const auto sgmm = f.dir / "M.sgmm";
  const CliRun enc = run_gmm({"encode", (f.dir / "M.json").string(), "--output", sgmm.string()});
  ASSERT_EQ(enc.exit_code, 0) << enc.transcript();
  EXPECT_EQ(std::filesystem::file_size(sgmm), 68 + 17 * k);
  EXPECT_EQ(std::filesystem::file_size(sgmm),
            load_json(f.dir / "R.json")["bytes_compact"].get<std::size_t>());
  EXPECT_EQ(test::read_file(sgmm).substr(0, 4), "SGMC");

  const auto back = f.dir / "D.json";
  const CliRun dec = run_gmm({"decode", sgmm.string(), "--output", back.string()});
  ASSERT_EQ(dec.exit_code, 0) << dec.transcript();
  const MapFile decoded = load_map_checked(back);
  EXPECT_EQ(decoded.components.size(), k);
  EXPECT_EQ(decoded.support, original.support);
  EXPECT_EQ(decoded.pose, original.pose);
  const double before = naive_mean_log_likelihood(original, f.cloud);
  const double after = naive_mean_log_likelihood(decoded, f.cloud);
  EXPECT_LT(std::abs(after - before), 0.02);

  const CliRun score = run_gmm({"score", back.string(), (f.dir / "tunnel.ply").string()});
  ASSERT_EQ(score.exit_code, 0) << score.transcript();
  EXPECT_NEAR(printed_number(score), after, 1e-6);

  // Encoding the decoded map again gives a file of the same size.
  const CliRun again = run_gmm({"encode", back.string(), "--output", (f.dir / "again.sgmm").string()});
  ASSERT_EQ(again.exit_code, 0) << again.transcript();
  EXPECT_EQ(std::filesystem::file_size(f.dir / "again.sgmm"), 68 + 17 * k);
}

TEST(SpeleoGmmCodec, AHandWrittenMapSurvivesTheRoundTripWithItsMomentsNearlyIntact) {
  test::ScratchDir dir;
  test::write_file(dir / "M.json", kThreeComponents);
  ASSERT_EQ(run_gmm({"encode", (dir / "M.json").string(), "--output", (dir / "M.sgmm").string()}).exit_code,
            0);
  EXPECT_EQ(std::filesystem::file_size(dir / "M.sgmm"), 68u + 17u * 3u);
  ASSERT_EQ(run_gmm({"decode", (dir / "M.sgmm").string(), "--output", (dir / "D.json").string()}).exit_code,
            0);
  const MapFile a = load_map_checked(dir / "M.json");
  const MapFile b = load_map_checked(dir / "D.json");
  ASSERT_EQ(b.components.size(), 3u);
  EXPECT_EQ(b.support, 1234u);
  const Moments ma = mixture_moments(a), mb = mixture_moments(b);
  EXPECT_LT((ma.mean - mb.mean).norm(), 1e-3);
  EXPECT_LT((ma.cov - mb.cov).norm(), 0.02 * ma.cov.norm());
}

}  // namespace
}  // namespace speleo::cli_test
