#include "gmm_commands.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/reference_em.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::tools {
namespace {

/// "fx,fy,cx,cy" -> intrinsics (image size filled in from the image).
sensors::CameraIntrinsics parse_camera(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(x)) {
      throw std::invalid_argument("--camera: '" + item + "' is not a number (expected fx,fy,cx,cy)");
    }
    v.push_back(x);
  }
  if (v.size() != 4)
    throw std::invalid_argument("--camera: expected 4 numbers fx,fy,cx,cy, got " + std::to_string(v.size()));
  sensors::CameraIntrinsics k;
  k.fx = v[0], k.fy = v[1], k.cx = v[2], k.cy = v[3];
  k.min_range = 0.0;
  k.max_range = std::numeric_limits<double>::max();
  return k;
}

sensors::PointCloud load_points(const InputArgs& in) {
  io::CloudReadOptions options;
  options.depth_scale = in.depth_scale;
  options.max_range = in.max_range;
  if (in.input.extension() == ".png") {
    if (!in.camera)
      throw io::ReadError(in.input, "a depth PNG needs camera intrinsics (--camera fx,fy,cx,cy)");
    sensors::CameraIntrinsics k = parse_camera(*in.camera);
    const sensors::DepthImage depth = io::read_depth_png(in.input, in.depth_scale);  // for its size
    k.width = depth.width, k.height = depth.height;
    options.camera = k;
  }
  sensors::PointCloud points = io::read_cloud(in.input, options).valid_points();
  if (points.empty()) throw io::ReadError(in.input, "no valid points");
  return points;
}

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

nlohmann::json fit_report(const gmm::FitResult& fit, const gmm::KeyframeGmm& kf, std::size_t points,
                          double fit_ms, double mean_ll) {
  return {{"points", points},
          {"components", fit.mixture.size()},
          {"fit_ms", fit_ms},
          {"iterations", fit.iterations},
          {"converged", fit.converged},
          {"cells", fit.cells},
          {"reseeded", fit.reseeded},
          {"dropped", fit.dropped},
          {"mean_log_likelihood", mean_ll},
          {"bytes_paper", gmm::encode_paper(kf).size()},
          {"bytes_compact", gmm::encode_compact(kf).size()}};
}

/// Writes the map and report only once both are complete, each atomically.
void write_outputs(const std::filesystem::path& map_path, const gmm::KeyframeGmm& kf,
                   const std::filesystem::path& report_path, const nlohmann::json& report) {
  const std::string map_text = io::to_map_json(kf);
  const std::string report_text = report.dump(2) + "\n";
  if (!map_path.empty()) io::write_file_atomic(map_path, map_text);
  if (!report_path.empty()) io::write_file_atomic(report_path, report_text);
}

void print_summary(const nlohmann::json& r, const std::string& source) {
  std::printf(
      "%s: %zu points -> %zu components in %.1f ms (%d iterations); mean log-likelihood %.4f nats/point\n",
      source.c_str(), r["points"].get<std::size_t>(), r["components"].get<std::size_t>(),
      r["fit_ms"].get<double>(), r["iterations"].get<int>(), r["mean_log_likelihood"].get<double>());
  std::printf("wire size: %zu bytes in the paper's form, %zu bytes compact\n",
              r["bytes_paper"].get<std::size_t>(), r["bytes_compact"].get<std::size_t>());
}

std::vector<std::uint8_t> as_bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

}  // namespace

int run_fit(const FitArgs& args) {
  const sensors::PointCloud points = load_points(args.in);
  gmm::EmOptions options;
  options.components = args.components;
  options.max_iterations = args.max_iterations;
  options.tolerance = args.tolerance;
  options.seed = args.seed;
  if (args.regularisation > 0.0) options.covariance_regularisation = args.regularisation;
  if (args.cells > 0) options.target_cells = args.cells;
  if (points.size() < static_cast<std::size_t>(args.components)) {
    throw io::ReadError(args.in.input, "--components " + std::to_string(args.components) +
                                           " exceeds the number of valid points (" +
                                           std::to_string(points.size()) + ")");
  }
  const double t0 = now_ms();
  const gmm::FitResult fit =
      args.reference ? gmm::fit_gmm_reference(points, options) : gmm::fit_gmm(points, options);
  const double fit_ms = now_ms() - t0;
  const gmm::KeyframeGmm kf{fit.mixture, geometry::Pose{}};
  const nlohmann::json report =
      fit_report(fit, kf, points.size(), fit_ms, fit.mixture.mean_log_likelihood(points));
  write_outputs(args.output, kf, args.report, report);
  print_summary(report, args.in.input.string());
  return 0;
}

int run_score(const std::filesystem::path& map, const InputArgs& in) {
  const gmm::KeyframeGmm kf = io::read_map_json(map);
  const sensors::PointCloud points = load_points(in);
  std::printf("%.6f\n", kf.mixture.mean_log_likelihood(points));
  return 0;
}

int run_sample(const SampleArgs& args) {
  const gmm::KeyframeGmm kf = io::read_map_json(args.map);
  if (args.count == 0 || args.count > 100'000'000) {
    throw std::invalid_argument("--count: must be in 1..100000000");
  }
  std::mt19937_64 rng(args.seed);
  io::write_ply(args.output, kf.mixture.sample(args.count, rng));
  return 0;
}

int run_encode(const CodecArgs& args) {
  const gmm::KeyframeGmm kf = io::read_map_json(args.input);
  const std::vector<std::uint8_t> bytes = gmm::encode_compact(kf);
  io::write_file_atomic(args.output,
                        std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  std::printf("%s: %zu components -> %zu bytes (paper form: %zu)\n", args.output.c_str(), kf.mixture.size(),
              bytes.size(), gmm::paper_bytes(kf.mixture.size()));
  return 0;
}

int run_decode(const CodecArgs& args) {
  const std::vector<std::uint8_t> bytes = as_bytes(io::read_file(args.input));
  const gmm::DecodeResult decoded = gmm::decode_compact(bytes);
  if (!decoded) throw io::ReadError(args.input, decoded.error);
  io::write_map_json(args.output, *decoded.value);
  return 0;
}

int run_demo(const std::filesystem::path& output, const std::filesystem::path& report_path) {
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect().decimated(2));
  const sensors::PointCloud points = camera.to_points(sensors::SyntheticTunnel().render(camera));
  const double t0 = now_ms();
  const gmm::FitResult fit = gmm::fit_gmm(points, gmm::EmOptions{});
  const double fit_ms = now_ms() - t0;
  const gmm::KeyframeGmm kf{fit.mixture, geometry::Pose{}};
  const nlohmann::json report =
      fit_report(fit, kf, points.size(), fit_ms, fit.mixture.mean_log_likelihood(points));
  write_outputs(output, kf, report_path, report);
  print_summary(report, "synthetic rough tunnel, 320x240 depth frame");
  return 0;
}

}  // namespace speleo::tools
