#include "gmm_bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "machine_info.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/reference_em.hpp"
#include "speleo/gmm/wire_size.hpp"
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

/// Fast fits of one configuration over several seeds: CPU-time median per seed, likelihood per seed.
nlohmann::json bench_fast(const sensors::PointCloud& points, gmm::EmOptions em,
                          const GmmBenchOptions& options, gmm::FitResult& first) {
  std::vector<double> times, lls;
  nlohmann::json per_seed = nlohmann::json::array();
  for (int s = 0; s < options.seeds; ++s) {
    em.seed = static_cast<std::uint64_t>(s + 1);
    gmm::GmmFitter fitter(em);  // one fitter per stream, as on a robot: working memory is reused
    std::vector<double> seed_times;
    gmm::FitResult fit;
    for (int r = 0; r < options.repeats; ++r) {
      const double t0 = thread_cpu_ms();
      fit = fitter.fit(points);
      seed_times.push_back(thread_cpu_ms() - t0);
    }
    std::sort(seed_times.begin(), seed_times.end());
    const double ll = fit.mixture.mean_log_likelihood(points);
    times.push_back(seed_times[seed_times.size() / 2]);
    lls.push_back(ll);
    per_seed.push_back({{"seed", em.seed},
                        {"median_ms", seed_times[seed_times.size() / 2]},
                        {"iterations", fit.iterations},
                        {"split_merge_moves_applied", fit.split_merge_moves},
                        {"components", fit.mixture.size()},
                        {"mean_log_likelihood", ll}});
    if (s == 0) first = fit;
  }
  std::vector<double> sorted_times = times;
  std::sort(sorted_times.begin(), sorted_times.end());
  double mean_ll = 0.0;
  for (double v : lls) mean_ll += v / static_cast<double>(lls.size());
  return {{"max_iterations", em.max_iterations},
          {"split_merge_moves", em.split_merge_moves},
          {"median_ms", sorted_times[sorted_times.size() / 2]},
          {"mean_log_likelihood", mean_ll},
          {"min_log_likelihood", *std::min_element(lls.begin(), lls.end())},
          {"cells", first.cells},
          {"per_seed", per_seed}};
}

nlohmann::json bench_resolution(const sensors::OrganisedCloud& frame, const GmmBenchOptions& options,
                                bool run_reference) {
  const sensors::PointCloud points = frame.valid_points();
  gmm::EmOptions em;
  em.components = options.components;
  em.split_merge_moves = options.split_merge_moves;
  nlohmann::json row{{"width", frame.width}, {"height", frame.height}, {"valid_points", points.size()}};
  gmm::FitResult fast;
  row["fast"] = bench_fast(points, em, options, fast);
  gmm::EmOptions budget = em;
  budget.max_iterations = options.budget_iterations;
  gmm::FitResult budget_fit;
  row["fast_budget"] = bench_fast(points, budget, options, budget_fit);
  const double fast_ll = row["fast"]["mean_log_likelihood"].get<double>();
  const double fast_ms = row["fast"]["median_ms"].get<double>();
  const gmm::KeyframeGmm kf{fast.mixture, geometry::Pose{}};
  const std::vector<std::uint8_t> compact = gmm::encode_compact(kf);
  const gmm::DecodeResult decoded = gmm::decode_compact(compact);
  const double seed1_ll = fast.mixture.mean_log_likelihood(points);
  const double compact_ll = decoded ? decoded.value->mixture.mean_log_likelihood(points) : std::nan("");
  row["bytes_paper"] = gmm::encode_paper(kf).size();
  row["bytes_compact"] = compact.size();
  row["compact_ll_cost_nats"] = seed1_ll - compact_ll;
  std::fprintf(
      stderr,
      "  %dx%d fast: median %.2f ms, mean LL %.4f over %d seeds; %d-iteration budget: %.2f ms, %.4f\n",
      frame.width, frame.height, fast_ms, fast_ll, options.seeds, options.budget_iterations,
      row["fast_budget"]["median_ms"].get<double>(), row["fast_budget"]["mean_log_likelihood"].get<double>());
  if (run_reference) {
    gmm::EmOptions ref_opt = em;
    ref_opt.split_merge_moves = 0;  // the reference is plain EM
    ref_opt.max_iterations = options.reference_iterations;
    const double t0 = thread_cpu_ms();
    const gmm::FitResult ref = gmm::fit_gmm_reference(points, ref_opt);
    const double ref_ms = thread_cpu_ms() - t0;
    const double ref_ll = ref.mixture.mean_log_likelihood(points);
    row["reference"] = {{"ms", ref_ms},
                        {"iterations", ref.iterations},
                        {"components", ref.mixture.size()},
                        {"mean_log_likelihood", ref_ll}};
    row["speedup"] = ref_ms / fast_ms;
    row["ll_gap_nats"] = ref_ll - fast_ll;
    row["speedup_budget"] = ref_ms / row["fast_budget"]["median_ms"].get<double>();
    row["ll_gap_nats_budget"] = ref_ll - row["fast_budget"]["mean_log_likelihood"].get<double>();
    std::fprintf(stderr, "  %dx%d reference: %.0f ms (%d iterations), LL %.4f, speed-up %.1fx\n", frame.width,
                 frame.height, ref_ms, ref.iterations, ref_ll, ref_ms / fast_ms);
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
