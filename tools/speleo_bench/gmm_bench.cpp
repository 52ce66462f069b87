#include "gmm_bench.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "machine_info.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/gmm/reference_em.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::bench {
namespace {

/// CPU time of this thread in milliseconds: what "one core" means, and robust against other load.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

sensors::OrganisedCloud load_frame(const GmmBenchOptions& options) {
  if (!options.input.empty()) return io::read_cloud(options.input);
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect());
  return camera.to_organised_cloud(sensors::SyntheticTunnel().render(camera));
}

nlohmann::json bench_resolution(const sensors::OrganisedCloud& frame, const GmmBenchOptions& options,
                                bool run_reference) {
  const sensors::PointCloud points = frame.valid_points();
  gmm::EmOptions em;
  em.components = options.components;
  nlohmann::json row{{"width", frame.width}, {"height", frame.height}, {"valid_points", points.size()}};
  std::vector<double> times;
  gmm::FitResult fast;
  gmm::GmmFitter fitter(em);  // one fitter per stream, as on a robot: working memory is reused
  for (int r = 0; r < options.repeats; ++r) {
    const double t0 = thread_cpu_ms();
    fast = fitter.fit(points);
    times.push_back(thread_cpu_ms() - t0);
  }
  std::sort(times.begin(), times.end());
  const double fast_ll = fast.mixture.mean_log_likelihood(points);
  const gmm::KeyframeGmm kf{fast.mixture, geometry::Pose{}};
  const std::vector<std::uint8_t> compact = gmm::encode_compact(kf);
  const gmm::DecodeResult decoded = gmm::decode_compact(compact);
  const double compact_ll = decoded ? decoded.value->mixture.mean_log_likelihood(points) : std::nan("");
  row["bytes_paper"] = gmm::encode_paper(kf).size();
  row["bytes_compact"] = compact.size();
  row["compact_ll_cost_nats"] = fast_ll - compact_ll;
  row["fast"] = {
      {"median_ms", times[times.size() / 2]}, {"min_ms", times.front()},         {"max_ms", times.back()},
      {"iterations", fast.iterations},        {"points_used", fast.points_used}, {"cells", fast.cells},
      {"components", fast.mixture.size()},    {"mean_log_likelihood", fast_ll}};
  std::fprintf(stderr, "  %dx%d fast: median %.2f ms, LL %.4f\n", frame.width, frame.height,
               times[times.size() / 2], fast_ll);
  if (run_reference) {
    gmm::EmOptions ref_opt = em;
    ref_opt.max_iterations = options.reference_iterations;
    const double t0 = thread_cpu_ms();
    const gmm::FitResult ref = gmm::fit_gmm_reference(points, ref_opt);
    const double ref_ms = thread_cpu_ms() - t0;
    const double ref_ll = ref.mixture.mean_log_likelihood(points);
    row["reference"] = {{"ms", ref_ms},
                        {"iterations", ref.iterations},
                        {"components", ref.mixture.size()},
                        {"mean_log_likelihood", ref_ll}};
    row["speedup"] = ref_ms / times[times.size() / 2];
    row["ll_gap_nats"] = ref_ll - fast_ll;
    std::fprintf(stderr, "  %dx%d reference: %.0f ms (%d iterations), LL %.4f, speed-up %.1fx\n", frame.width,
                 frame.height, ref_ms, ref.iterations, ref_ll, ref_ms / times[times.size() / 2]);
  }
  return row;
}

}  // namespace

int run_gmm_bench(const GmmBenchOptions& options) {
  const sensors::OrganisedCloud full = load_frame(options);
  if (!full.organised()) {
    std::cerr << "speleo-bench gmm: " << options.input << ": not an organised cloud (need WxH to decimate)\n";
    return 2;
  }
  const MachineInfo machine = machine_info();
  nlohmann::json out{
      {"benchmark", "gmm"},
      {"input", options.input.empty() ? "synthetic tunnel (640x480)" : options.input.string()},
      {"components", options.components},
      {"machine", {{"cpu", machine.cpu}, {"cores", machine.cores}, {"compiler", machine.compiler}}},
      {"date", machine.date_utc},
      {"threads", 1},
                     {"clock", "CPU time of the fitting thread (CLOCK_THREAD_CPUTIME_ID)"}};
  std::fprintf(stderr, "speleo-bench gmm: K = %d on %s\n", options.components,
               out["input"].get<std::string>().c_str());
  out["results"].push_back(bench_resolution(sensors::decimate(full, 2), options, true));
  out["results"].push_back(bench_resolution(full, options, !options.skip_full_reference));
  const std::string text = out.dump(2) + "\n";
  if (!options.output.empty()) io::write_file_atomic(options.output, text);
  std::cout << text;
  return 0;
}

}  // namespace speleo::bench
