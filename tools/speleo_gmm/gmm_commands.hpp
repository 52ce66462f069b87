#pragma once
/// @file gmm_commands.hpp
/// @brief The subcommands of `speleo-gmm`: fit, score, sample, encode, decode, demo.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "speleo/gmm/em_fit.hpp"

namespace speleo::tools {

/// How a point input is read (shared by fit and score).
struct InputArgs {
  std::filesystem::path input;
  std::optional<std::string> camera;  ///< "fx,fy,cx,cy", needed for depth PNGs
  double depth_scale = 1000.0;        ///< PNG units per metre (TUM: 5000, Kinect: 1000)
  double max_range = std::numeric_limits<double>::infinity();
};

struct FitArgs {
  InputArgs in;
  int components = 100;
  int max_iterations = gmm::EmOptions{}.max_iterations;
  double tolerance = gmm::EmOptions{}.tolerance;
  double regularisation = 0.0;  ///< 0 = the fitter's default
  std::size_t cells = 0;        ///< 0 = the fitter's default
  std::uint64_t seed = 1;
  bool reference = false;  ///< use the straightforward reference EM
  std::filesystem::path output;
  std::filesystem::path report;
};

struct SampleArgs {
  std::filesystem::path map;
  std::size_t count = 0;
  std::uint64_t seed = 1;
  std::filesystem::path output;
};

struct CodecArgs {
  std::filesystem::path input;
  std::filesystem::path output;
};

/// Each returns the process exit code; errors are thrown (main prints them and exits non-zero).
[[nodiscard]] int run_fit(const FitArgs& args);
[[nodiscard]] int run_score(const std::filesystem::path& map, const InputArgs& in);
[[nodiscard]] int run_sample(const SampleArgs& args);
[[nodiscard]] int run_encode(const CodecArgs& args);
[[nodiscard]] int run_decode(const CodecArgs& args);
/// The main job's first form: fit a GMM to a synthetic depth frame of a rough tunnel.
[[nodiscard]] int run_demo(const std::filesystem::path& output, const std::filesystem::path& report);

}  // namespace speleo::tools
