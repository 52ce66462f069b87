#include "explore_output.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "speleo/explore/time_to_coverage.hpp"

namespace speleo::bench {
namespace {

baselines::PlotSeries series(const std::string& label, std::array<std::uint8_t, 3> colour,
                             const std::vector<explore::CoverageSample>& c) {
  baselines::PlotSeries s{label, colour, {}, {}};
  for (const auto& x : c) {
    s.x.push_back(x.time);
    s.y.push_back(100.0 * x.coverage);
  }
  return s;
}

constexpr std::array<std::array<std::uint8_t, 3>, 8> kColours = {{{31, 119, 180},
                                                                  {255, 127, 14},
                                                                  {44, 160, 44},
                                                                  {214, 39, 40},
                                                                  {148, 103, 189},
                                                                  {140, 86, 75},
                                                                  {227, 119, 194},
                                                                  {127, 127, 127}}};

}  // namespace

ExploreRate parse_explore_rate(const std::string& text) {
  if (text == "unlimited") return {"unlimited", std::numeric_limits<double>::infinity()};
  std::size_t used = 0;
  double mbit = 0.0;
  try {
    mbit = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(std::isfinite(mbit) && mbit > 0.0)) {
    throw std::invalid_argument("--rate: '" + text + "' is not a positive number of Mbit/s or 'unlimited'");
  }
  char key[32];
  std::snprintf(key, sizeof key, "%g", mbit);
  return {key, mbit * 1e6 / 8.0};
}

std::string trial_csv_name(const std::string& method, const std::string& rate, int trial) {
  return method + "_" + rate + "_trial" + std::to_string(trial) + ".csv";
}

std::string trial_csv(const explore::TrialResult& r) {
  std::ostringstream out;
  out << "time_s,coverage";
  for (std::size_t i = 0; i < r.sent_bytes.size(); ++i)
    out << ",robot" << i << "_sent_bytes,robot" << i << "_received_bytes,robot" << i << "_x,robot" << i
        << "_y,robot" << i << "_z";
  out << "\n";
  char buf[64];
  for (std::size_t s = 0; s < r.coverage.size(); ++s) {
    std::snprintf(buf, sizeof buf, "%.3f,%.6f", r.coverage[s].time, r.coverage[s].coverage);
    out << buf;
    for (std::size_t i = 0; i < r.sent_bytes.size(); ++i) {
      const Eigen::Vector3d& p = r.robots[i].path[s];
      std::snprintf(buf, sizeof buf, ",%.0f,%.0f,%.3f,%.3f,%.3f", r.sent_bytes[i][s], r.received_bytes[i][s],
                    p.x(), p.y(), p.z());
      out << buf;
    }
    out << "\n";
  }
  return out.str();
}

nlohmann::json trial_levels_json(const explore::TrialResult& r) {
  nlohmann::json levels = nlohmann::json::object();
  for (std::size_t l = 0; l < 4; ++l) {
    const auto t = explore::time_to_reach(r.coverage, kCoverageLevels[l]);
    levels[kCoverageLevelKeys[l]] = t ? nlohmann::json(*t) : nlohmann::json(nullptr);
  }
  return levels;
}

LevelsJson summarise_levels(const std::vector<explore::TrialResult>& trials, double duration_s) {
  LevelsJson out{nlohmann::json::object(), nlohmann::json::object()};
  for (std::size_t l = 0; l < 4; ++l) {
    std::vector<std::optional<double>> times;
    for (const auto& t : trials) times.push_back(explore::time_to_reach(t.coverage, kCoverageLevels[l]));
    const explore::LevelSummary s = explore::summarise(times, duration_s);
    out.levels[kCoverageLevelKeys[l]] = {
        {"mean", s.mean}, {"ci95", s.ci95 ? nlohmann::json(*s.ci95) : nlohmann::json(nullptr)}};
    out.reached[kCoverageLevelKeys[l]] = s.reached;
  }
  return out;
}

void write_explore_plots(const std::filesystem::path& dir, const std::string& method, const std::string& rate,
                         const std::vector<explore::TrialResult>& trials,
                         std::vector<baselines::PlotSeries>& means) {
  baselines::LinePlot cov;
  cov.title = "coverage " + method + " " + rate;
  cov.x_label = "time s";
  cov.y_label = "coverage %";
  std::vector<explore::CoverageSample> mean = trials.front().coverage;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    if (k < 6)
      cov.series.push_back(series("trial " + std::to_string(k + 1), kColours[k % 8], trials[k].coverage));
    for (std::size_t s = 0; s < mean.size(); ++s) {
      if (k > 0) mean[s].coverage += trials[k].coverage[std::min(s, trials[k].coverage.size() - 1)].coverage;
    }
  }
  for (auto& s : mean) s.coverage /= static_cast<double>(trials.size());
  cov.series.push_back(series("mean", {0, 0, 0}, mean));
  baselines::write_line_plot_png(cov, dir / ("coverage_" + method + "_" + rate + ".png"));
  means.push_back(series(method + " " + rate, kColours[means.size() % 8], mean));

  baselines::LinePlot data;  // the paper's Fig. 5 bottom: data sent and received per robot (trial 1)
  data.title = "data " + method + " " + rate + " trial 1";
  data.x_label = "time s";
  data.y_label = "kB";
  const explore::TrialResult& t = trials.front();
  for (std::size_t i = 0; i < t.sent_bytes.size(); ++i) {
    baselines::PlotSeries sent{"robot " + std::to_string(i) + " sent", kColours[(2 * i) % 8], {}, {}};
    baselines::PlotSeries recv{"robot " + std::to_string(i) + " received", kColours[(2 * i + 1) % 8], {}, {}};
    for (std::size_t s = 0; s < t.coverage.size(); ++s) {
      sent.x.push_back(t.coverage[s].time);
      sent.y.push_back(t.sent_bytes[i][s] / 1e3);
      recv.x.push_back(t.coverage[s].time);
      recv.y.push_back(t.received_bytes[i][s] / 1e3);
    }
    data.series.push_back(std::move(sent));
    data.series.push_back(std::move(recv));
  }
  baselines::write_line_plot_png(data, dir / ("data_" + method + "_" + rate + ".png"));
}

void write_mean_plot(const std::filesystem::path& dir, const std::vector<baselines::PlotSeries>& means) {
  baselines::LinePlot all;
  all.title = "mean coverage";
  all.x_label = "time s";
  all.y_label = "coverage %";
  all.series = means;
  baselines::write_line_plot_png(all, dir / "coverage_mean.png");
}

}  // namespace speleo::bench
