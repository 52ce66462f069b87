#pragma once
/// @file cli_oracles.hpp
/// @brief What the speleo-gmm CLI tests check against, written independently of the code under test:
/// running the binary with stdout and stderr apart, a naive double-precision log-likelihood, mixture
/// moments in closed form, a PLY vertex reader, PCD and 8-bit PNG writers, and a decoder for the real
/// Kinect frame's binary_compressed PCD.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace speleo::cli_test {

/// The speleo-gmm binary of this build tree.
[[nodiscard]] std::filesystem::path gmm_binary();

struct CliRun {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
  /// Everything, for failure messages.
  [[nodiscard]] std::string transcript() const;
};
/// Runs speleo-gmm with @p args (no shell), stdout and stderr captured separately; the child is killed
/// by SIGALRM after @p timeout_s.
[[nodiscard]] CliRun run_gmm(const std::vector<std::string>& args, unsigned timeout_s = 120);

/// One component of a MAP.json, in double precision.
struct Component {
  double weight = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
};
struct MapFile {
  std::uint64_t support = 0;
  std::vector<double> pose;
  std::vector<Component> components;
};
/// Parses MAP.json with nlohmann directly (not the project's reader) and checks it has exactly the schema
/// {"support": N, "pose": [6], "components": [{"weight", "mean": [3], "cov": [6]}]}; on a mismatch
/// adds a gtest failure and returns what it could read.
[[nodiscard]] MapFile load_map_checked(const std::filesystem::path& path);

/// Mean over @p points of log sum_k w_k N(x; mu_k, Sigma_k): every point against every component, double
/// precision, Cholesky per component, log-sum-exp per point.
[[nodiscard]] double naive_mean_log_likelihood(const MapFile& map,
                                               const std::vector<Eigen::Vector3f>& points);

/// Closed-form moments of the mixture: mean = sum w mu, cov = sum w (Sigma + mu mu^T) - mean mean^T.
struct Moments {
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
};
[[nodiscard]] Moments mixture_moments(const MapFile& map);

/// Reads a binary little-endian PLY with float x y z vertices (header parsed here); adds a gtest failure
/// when the header's vertex count disagrees with the file's size.
[[nodiscard]] std::vector<Eigen::Vector3f> read_ply_vertices(const std::filesystem::path& path);

/// Points as PCD v0.7, x y z float, "DATA ascii" or "DATA binary"; NaN points are kept.
void write_pcd(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points, bool binary);

/// An 8-bit greyscale PNG (stored deflate blocks), for "an 8-bit PNG given as depth".
void write_png_gray8(const std::filesystem::path& path, int width, int height,
                     const std::vector<std::uint8_t>& pixels);

/// An organised cloud read from a PCD with an x y z float prefix (DATA binary_compressed, LZF).
struct RawCloud {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> points;  ///< width * height, row by row, NaN where there is no return
};
[[nodiscard]] RawCloud read_compressed_pcd(const std::filesystem::path& path);

[[nodiscard]] std::size_t count_finite(const std::vector<Eigen::Vector3f>& points);
[[nodiscard]] std::vector<Eigen::Vector3f> finite_only(const std::vector<Eigen::Vector3f>& points);

/// Parses a JSON file (gtest failure and null on error).
[[nodiscard]] nlohmann::json load_json(const std::filesystem::path& path);

/// Checks REPORT.json has every field the issue names, with sensible types; returns it.
[[nodiscard]] nlohmann::json load_report_checked(const std::filesystem::path& path);

/// The number speleo-gmm score printed (the last line of stdout).
[[nodiscard]] double printed_number(const CliRun& run);

}  // namespace speleo::cli_test
