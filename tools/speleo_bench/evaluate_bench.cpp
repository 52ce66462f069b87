#include "evaluate_bench.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "machine_info.hpp"
#include "progress_bar.hpp"
#include "speleo/baselines/fidelity.hpp"
#include "speleo/baselines/line_plot.hpp"
#include "speleo/baselines/octomap_baseline.hpp"
#include "speleo/baselines/og_codec.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/occupancy/gmm_update.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::bench {
namespace {

using baselines::VoxelSet;
using occupancy::Lattice;
using occupancy::OccupancyGrid;
using occupancy::VoxelKey;

constexpr std::array<double, 3> kResolutions = {0.025, 0.05, 0.1};
constexpr std::array<const char*, 3> kResolutionLabels = {"0.025", "0.05", "0.1"};

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  void add(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
};

/// A window on the lattice anchored at 0 (OctoMap's voxel boundaries) covering @p box plus one voxel.
OccupancyGrid make_grid(const Box& box, double resolution) {
  const Lattice lattice(resolution);
  const VoxelKey kmin = lattice.key(box.lo) - VoxelKey::Constant(1);
  const VoxelKey kmax = lattice.key(box.hi) + VoxelKey::Constant(1);
  occupancy::OccupancyGridOptions o;
  o.resolution = resolution;
  std::uint64_t total = 1;
  for (int i = 0; i < 3; ++i) {
    o.dims[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(kmax[i] - kmin[i] + 1);
    total *= o.dims[static_cast<std::size_t>(i)];
  }
  if (total > 400'000'000) throw std::runtime_error("the scan needs a grid of more than 4e8 voxels");
  OccupancyGrid grid(o);
  grid.move_to(kmin);
  return grid;
}

nlohmann::json scores_json(const baselines::OccupancyScores& s) {
  return {{"f1", s.f1},
          {"precision", s.precision},
          {"recall", s.recall},
          {"true_positives", s.true_positives},
          {"false_positives", s.false_positives},
          {"false_negatives", s.false_negatives}};
}

/// The GMM's reconstruction window: the scan's box united with each component's mean +- 3 sigma, clipped
/// to the scan's box grown by 1 m (samples outside are clipped by the grid, see docs/evaluation.md).
Box gmm_box(const gmm::GaussianMixture& m, const Box& scan) {
  Box b = scan;
  for (const gmm::Gaussian& g : m.components()) {
    const Eigen::Vector3d mean = g.mean.cast<double>();
    const Eigen::Vector3d sigma = g.cov.diagonal().cast<double>().cwiseMax(0.0).cwiseSqrt();
    b.add(mean - 3.0 * sigma);
    b.add(mean + 3.0 * sigma);
  }
  b.lo = b.lo.cwiseMax(scan.lo - Eigen::Vector3d::Constant(1.0));
  b.hi = b.hi.cwiseMin(scan.hi + Eigen::Vector3d::Constant(1.0));
  return b;
}

struct GmmResult {
  int components_requested = 0;
  std::size_t components = 0;
  std::size_t bytes = 0;
  std::size_t bytes_compact = 0;
  std::array<baselines::OccupancyScores, 3> scores{}, scores_compact{};
  baselines::ChamferDistance chamfer, chamfer_compact;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

int run_evaluate(const EvaluateOptions& options) {
  const double t_start = thread_cpu_seconds();
  if (options.output.empty()) throw std::invalid_argument("--output is required");
  const sensors::PointCloud points = io::read_cloud(options.scan).valid_points();
  const Eigen::Vector3f origin = Eigen::Vector3f::Zero();  // a scan is in its sensor's frame
  Box scan_box;
  scan_box.add(origin.cast<double>());
  for (const auto& p : points) scan_box.add(p.cast<double>());

  std::set<int> ks(options.sweep.begin(), options.sweep.end());
  ks.insert(options.components);
  for (int k : ks) {
    if (k < 1 || static_cast<std::size_t>(k) > points.size())
      throw std::invalid_argument("K = " + std::to_string(k) + " needs between 1 and the scan's " +
                                  std::to_string(points.size()) + " points");
  }
  // Steps: per resolution truth + OG + OM; per K a fit, per encoding 3 reconstructions and a Chamfer.
  ProgressBar bar(3 * 3 + ks.size() * (1 + 2 * 4), !options.quiet);
  std::filesystem::create_directories(options.output);

  // Ground truth and baselines, per resolution.
  std::array<VoxelSet, 3> truth;
  nlohmann::json og = nlohmann::json::object(), om = nlohmann::json::object();
  for (std::size_t r = 0; r < kResolutions.size(); ++r) {
    const double res = kResolutions[r];
    const std::string label = kResolutionLabels[r];
    truth[r] = baselines::voxels_of_points(points, Lattice(res));
    bar.step("truth " + label + " m");

    OccupancyGrid grid = make_grid(scan_box, res);
    grid.mark_changes();
    const occupancy::InsertStats ins = grid.insert_points(origin, points);
    const occupancy::ChangeSet changes = grid.changes();
    const std::vector<std::uint8_t> og_wire = baselines::encode_og_change_set(changes);
    if (og_wire.size() != baselines::og_bytes(changes.cells.size()))
      throw std::logic_error("OG change set is not 8 N + 24 bytes");
    const baselines::OgDecodeResult og_back = baselines::decode_og_change_set(og_wire, {res, {0, 0, 0}});
    bool og_exact = og_back.ok();
    if (og_exact) {
      occupancy::OccupancyGridOptions ro = grid.options();
      OccupancyGrid receiver(ro);
      receiver.apply_changes(*og_back.value);
      og_exact = receiver.offset() == grid.offset() &&
                 std::equal(receiver.values().begin(), receiver.values().end(), grid.values().begin(),
                            [](float a, float b) {
                              return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
                            });
    }
    const baselines::OccupancyScores og_scores =
        baselines::score_occupancy(baselines::occupied_voxels(grid), truth[r]);
    nlohmann::json og_row = scores_json(og_scores);
    og_row["bytes"] = og_wire.size();
    og_row["changed_voxels"] = changes.cells.size();
    og_row["dims"] = changes.dims;
    og_row["occupied_updates"] = ins.occupied_updates;
    og_row["free_updates"] = ins.free_updates;
    og_row["decoded_exactly"] = og_exact;
    og[label] = og_row;
    bar.step("OG " + label + " m");

    baselines::OctoMapOptions omo;
    omo.resolution = res;
    baselines::OctoMapModel tree(omo);
    tree.insert_scan(origin, points);
    const std::vector<std::uint8_t> ot = tree.serialise();
    const baselines::OctoMapDecodeResult om_back = baselines::decode_octomap(ot);
    const bool om_exact = om_back.ok() && om_back.value->leaves() == tree.leaves();
    nlohmann::json om_row = scores_json(baselines::score_occupancy(tree.occupied_voxels(), truth[r]));
    om_row["bytes"] = ot.size();
    om_row["nodes"] = tree.node_count();
    om_row["leaves"] = tree.leaf_count();
    om_row["decoded_exactly"] = om_exact;
    om[label] = om_row;
    bar.step("OM " + label + " m");
  }

  // GMMs: fit, encode both ways, reconstruct occupancy from each decoded form, Chamfer of resampled points.
  std::map<int, GmmResult> gmms;
  for (int k : ks) {
    gmm::EmOptions em;
    em.components = k;
    em.seed = options.seed;
    const gmm::FitResult fit = gmm::fit_gmm(points, em);
    bar.step("fit K = " + std::to_string(k));
    const gmm::KeyframeGmm kf{fit.mixture, geometry::Pose{}};
    const std::vector<std::uint8_t> paper = gmm::encode_paper(kf);
    const std::vector<std::uint8_t> compact = gmm::encode_compact(kf);
    const gmm::DecodeResult paper_back = gmm::decode_paper(paper);
    const gmm::DecodeResult compact_back = gmm::decode_compact(compact);
    if (!paper_back) throw std::runtime_error("paper form does not decode: " + paper_back.error);
    if (!compact_back) throw std::runtime_error("compact form does not decode: " + compact_back.error);
    GmmResult g;
    g.components_requested = k;
    g.components = fit.mixture.size();
    g.bytes = paper.size();
    g.bytes_compact = compact.size();
    for (int enc = 0; enc < 2; ++enc) {
      const gmm::GaussianMixture& m = (enc == 0 ? paper_back : compact_back).value->mixture;
      const std::string name = std::string(enc == 0 ? "paper" : "compact") + " K = " + std::to_string(k);
      const Box box = gmm_box(m, scan_box);
      for (std::size_t r = 0; r < kResolutions.size(); ++r) {
        OccupancyGrid grid = make_grid(box, kResolutions[r]);
        std::mt19937_64 rng(options.seed);
        (void)occupancy::update_from_gmm(grid, m, origin.cast<double>(), rng);
        (enc == 0 ? g.scores : g.scores_compact)[r] =
            baselines::score_occupancy(baselines::occupied_voxels(grid), truth[r]);
        bar.step(name + " at " + kResolutionLabels[r] + " m");
      }
      std::mt19937_64 rng(options.seed);
      const std::vector<Eigen::Vector3f> samples = m.sample(m.support_size(), rng);
      (enc == 0 ? g.chamfer : g.chamfer_compact) = baselines::chamfer_distance(samples, points);
      bar.step(name + " Chamfer");
    }
    gmms[k] = g;
  }

  // memory_table.json: the shape, extra fields beside.
  const GmmResult& main = gmms.at(options.components);
  auto per_res = [](const std::array<baselines::OccupancyScores, 3>& s,
                    double baselines::OccupancyScores::*f) {
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t r = 0; r < 3; ++r) j[kResolutionLabels[r]] = s[r].*f;
    return j;
  };
  auto chamfer_json = [](const baselines::ChamferDistance& c) {
    return nlohmann::json{
        {"symmetric_m", c.symmetric}, {"gmm_to_scan_m", c.a_to_b}, {"scan_to_gmm_m", c.b_to_a}};
  };
  nlohmann::json table{
      {"gmm",
       {{"components", main.components},
        {"components_requested", main.components_requested},
        {"bytes", main.bytes},
        {"bytes_compact", main.bytes_compact},
        {"f1", per_res(main.scores, &baselines::OccupancyScores::f1)},
        {"precision", per_res(main.scores, &baselines::OccupancyScores::precision)},
        {"recall", per_res(main.scores, &baselines::OccupancyScores::recall)},
        {"f1_compact", per_res(main.scores_compact, &baselines::OccupancyScores::f1)},
        {"chamfer", chamfer_json(main.chamfer)},
        {"chamfer_compact", chamfer_json(main.chamfer_compact)}}},
      {"og", og},
      {"om", om},
      {"scan",
       {{"file", options.scan.filename().string()}, {"points", points.size()}, {"seed", options.seed}}}};
  io::write_file_atomic(options.output / "memory_table.json", table.dump(2) + "\n");

  nlohmann::json curves = nlohmann::json::array();
  for (const auto& [k, g] : gmms) {
    curves.push_back({{"components_requested", k},
                      {"components", g.components},
                      {"bytes", g.bytes},
                      {"bytes_compact", g.bytes_compact},
                      {"f1", per_res(g.scores, &baselines::OccupancyScores::f1)},
                      {"f1_compact", per_res(g.scores_compact, &baselines::OccupancyScores::f1)},
                      {"chamfer", chamfer_json(g.chamfer)},
                      {"chamfer_compact", chamfer_json(g.chamfer_compact)}});
  }
  io::write_file_atomic(options.output / "curves.json", curves.dump(2) + "\n");

  // Markdown.
  std::ostringstream md;
  md << "# Memory table: " << options.scan.filename().string() << " (" << points.size() << " points, seed "
     << options.seed << ")\n\n"
     << "| method | 0.025 m bytes | 0.05 m bytes | 0.1 m bytes | F1 0.025 m | F1 0.05 m | F1 0.1 m |\n"
     << "|---|---|---|---|---|---|---|\n";
  auto f1s = [](const std::array<baselines::OccupancyScores, 3>& s) {
    return fmt("%.4f", s[0].f1) + " | " + fmt("%.4f", s[1].f1) + " | " + fmt("%.4f", s[2].f1);
  };
  const std::string b = std::to_string(main.bytes), bc = std::to_string(main.bytes_compact);
  md << "| GMM K = " << main.components << " (paper form) | " << b << " | " << b << " | " << b << " | "
     << f1s(main.scores) << " |\n";
  md << "| GMM K = " << main.components << " (compact) | " << bc << " | " << bc << " | " << bc << " | "
     << f1s(main.scores_compact) << " |\n";
  for (const auto& [name, j] : {std::pair<const char*, const nlohmann::json&>{"OG", og}, {"OM", om}}) {
    md << "| " << name;
    for (const char* l : kResolutionLabels) md << " | " << j[l]["bytes"].get<std::size_t>();
    for (const char* l : kResolutionLabels) md << " | " << fmt("%.4f", j[l]["f1"].get<double>());
    md << " |\n";
  }
  md << "\nOG / GMM bytes at 0.025 m: " << fmt("%.1f", og["0.025"]["bytes"].get<double>() / main.bytes)
     << "x; OM / GMM: " << fmt("%.1f", om["0.025"]["bytes"].get<double>() / main.bytes) << "x.\n"
     << "GMM Chamfer distance (symmetric, resampled vs raw): " << fmt("%.4f", main.chamfer.symmetric)
     << " m (paper form), " << fmt("%.4f", main.chamfer_compact.symmetric) << " m (compact).\n\n"
     << "## Fidelity against bytes\n\n| K | bytes | compact bytes | F1 0.025 | F1 0.05 | F1 0.1 | compact F1 "
        "0.1 | "
        "Chamfer m | compact Chamfer m |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [k, g] : gmms) {
    md << "| " << g.components << " | " << g.bytes << " | " << g.bytes_compact << " | " << f1s(g.scores)
       << " | " << fmt("%.4f", g.scores_compact[2].f1) << " | " << fmt("%.4f", g.chamfer.symmetric) << " | "
       << fmt("%.4f", g.chamfer_compact.symmetric) << " |\n";
  }
  io::write_file_atomic(options.output / "memory_table.md", md.str());

  // Plots: F1 against bytes at each resolution, Chamfer against bytes; paper form and compact form.
  if (gmms.size() >= 2) {
    auto curve = [&](bool compact, auto value) {
      baselines::PlotSeries s;
      s.label = compact ? "compact (68+17K)" : "paper form (40K+28)";
      s.colour = compact ? std::array<std::uint8_t, 3>{0, 90, 200} : std::array<std::uint8_t, 3>{200, 40, 30};
      for (const auto& [k, g] : gmms) {
        s.x.push_back(static_cast<double>(compact ? g.bytes_compact : g.bytes));
        s.y.push_back(value(g, compact));
      }
      return s;
    };
    for (std::size_t r = 0; r < 3; ++r) {
      baselines::LinePlot plot;
      plot.title = std::string("GMM occupancy F1 at ") + kResolutionLabels[r] + " m vs bytes";
      plot.x_label = "bytes";
      plot.y_label = "F1";
      plot.log_x = true;
      auto f1 = [r](const GmmResult& g, bool c) { return (c ? g.scores_compact : g.scores)[r].f1; };
      plot.series = {curve(false, f1), curve(true, f1)};
      baselines::write_line_plot_png(
          plot, options.output / (std::string("f1_vs_bytes_") + kResolutionLabels[r] + ".png"));
    }
    baselines::LinePlot plot;
    plot.title = "GMM Chamfer distance vs bytes";
    plot.x_label = "bytes";
    plot.y_label = "Chamfer m";
    plot.log_x = true;
    auto ch = [](const GmmResult& g, bool c) { return (c ? g.chamfer_compact : g.chamfer).symmetric; };
    plot.series = {curve(false, ch), curve(true, ch)};
    baselines::write_line_plot_png(plot, options.output / "chamfer_vs_bytes.png");
  }

  const MachineInfo machine = machine_info();
  const nlohmann::json run{
      {"cpu_seconds", thread_cpu_seconds() - t_start},
      {"threads", 1},
      {"machine", {{"cpu", machine.cpu}, {"cores", machine.cores}, {"compiler", machine.compiler}}},
      {"date", machine.date_utc},
      {"scan", options.scan.string()}};
  io::write_file_atomic(options.output / "run.json", run.dump(2) + "\n");
  std::cout << md.str();
  std::fprintf(stderr, "speleo-bench evaluate: %.1f s CPU\n", thread_cpu_seconds() - t_start);
  return 0;
}

}  // namespace speleo::bench
