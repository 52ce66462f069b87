#include "gmm_commands.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>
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
  // Depth 0 is "no return", never a point at the sensor: the smallest positive depth is the minimum.
  k.min_range = std::numeric_limits<double>::min();
  k.max_range = std::numeric_limits<double>::max();
  return k;
}

/// The reader matches extensions case-insensitively; so must the check for a depth PNG.
bool is_png(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png";
}

sensors::PointCloud load_points(const InputArgs& in) {
  io::CloudReadOptions options;
  options.depth_scale = in.depth_scale;
  options.max_range = in.max_range;
  if (is_png(in.input)) {
    if (!in.camera)
      throw io::ReadError(in.input, "a depth PNG needs camera intrinsics (--camera fx,fy,cx,cy)");
    sensors::CameraIntrinsics k;
    try {
      k = parse_camera(*in.camera);
    } catch (const std::invalid_argument& e) {
      throw io::ReadError(in.input, e.what());
    }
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

[[noreturn]] void fail_writing(const std::filesystem::path& path, const char* step, int err) {
  throw std::runtime_error(path.string() + ": " + step + " failed: " + std::strerror(err));
}

/// A complete, fsynced copy of @p bytes in a temporary file beside @p path (which it does not touch);
/// returns the temporary file's name. Errors name @p path.
std::string stage_file(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp-XXXXXX";
  std::string tmp = (dir / name).string();
  const int fd = mkstemp(tmp.data());
  if (fd < 0) fail_writing(path, "creating a temporary file", errno);
  auto abandon = [&](const char* step) {
    const int err = errno;
    close(fd);
    unlink(tmp.c_str());
    fail_writing(path, step, err);
  };
  for (std::size_t written = 0; written < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) abandon("writing");
    written += static_cast<std::size_t>(n);
  }
  if (fchmod(fd, 0644) != 0) abandon("setting permissions");
  if (fsync(fd) != 0) abandon("fsync");
  if (close(fd) != 0) {
    const int err = errno;
    unlink(tmp.c_str());
    fail_writing(path, "closing", err);
  }
  return tmp;
}

/// Writes the map and the report both or neither: each is first written completely to a temporary file
/// beside its destination, and only when both are on disk are they renamed into place. A failure before
/// that (a missing folder, a full disk) leaves every existing file as it was and no new one behind.
void write_outputs(const std::filesystem::path& map_path, const gmm::KeyframeGmm& kf,
                   const std::filesystem::path& report_path, const nlohmann::json& report) {
  const std::string map_text = io::to_map_json(kf);
  const std::string report_text = report.dump(2) + "\n";
  std::vector<std::pair<std::string, std::filesystem::path>> staged;  // temporary file, destination
  try {
    if (!map_path.empty()) staged.emplace_back(stage_file(map_path, map_text), map_path);
    if (!report_path.empty()) staged.emplace_back(stage_file(report_path, report_text), report_path);
  } catch (...) {
    for (const auto& [tmp, dest] : staged) unlink(tmp.c_str());
    throw;
  }
  for (std::size_t i = 0; i < staged.size(); ++i) {
    if (std::rename(staged[i].first.c_str(), staged[i].second.c_str()) != 0) {
      const int err = errno;
      for (std::size_t j = i; j < staged.size(); ++j) unlink(staged[j].first.c_str());
      fail_writing(staged[i].second, "renaming into place", err);
    }
  }
  for (const auto& [tmp, dest] : staged) {  // make the renames durable
    const std::filesystem::path dir =
        dest.has_parent_path() ? dest.parent_path() : std::filesystem::path(".");
    const int dfd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
      fsync(dfd);
      close(dfd);
    }
  }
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
