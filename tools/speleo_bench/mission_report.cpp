// `speleo-bench evaluate --mission`: cumulative bytes, fidelity scores and the results files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mission_results.hpp"
#include "mission_run_compare.hpp"
#include "speleo/baselines/line_plot.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::bench::mission_eval {

nlohmann::json fidelity_json(const Fidelity& f) {
  return {{"precision", f.precision},   {"recall", f.recall}, {"f1", f.f1},      {"predicted", f.predicted},
          {"on_surface", f.on_surface}, {"truth", f.truth},   {"found", f.found}};
}

namespace {

constexpr double kTimeEpsilon = 1e-9;

double seconds(std::uint64_t bytes, double bps) {
  return 8.0 * static_cast<double>(bytes) / bps;
}

nlohmann::json stream_json(const std::vector<Message>& messages, const MissionResults& r) {
  const auto bytes = cumulative_bytes(messages, r.flight_s);
  nlohmann::json b = nlohmann::json::array(), s = nlohmann::json::array();
  for (std::uint64_t v : bytes) {
    b.push_back(v);
    s.push_back(seconds(v, r.link_bits_per_second));
  }
  return {{"bytes", b}, {"seconds", s}, {"messages", messages.size()}};
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

/// "1.23e+05 B (3.9 s)" for a table cell.
std::string cell(std::uint64_t bytes, double bps) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.3g B (%.3g s)", static_cast<double>(bytes), seconds(bytes, bps));
  return buf;
}

std::string row(const std::string& name, const std::vector<Message>& m, const MissionResults& r) {
  std::string out = "| " + name + " |";
  for (std::uint64_t b : cumulative_bytes(m, r.flight_s)) out += " " + cell(b, r.link_bits_per_second) + " |";
  return out + "\n";
}

std::string fidelity_row(const std::string& name, const Fidelity& f) {
  return "| " + name + " | " + fixed(f.precision, 4) + " | " + fixed(f.recall, 4) + " | " + fixed(f.f1, 4) +
         " | " + std::to_string(f.predicted) + " |\n";
}

void write_plots(const MissionResults& r, const std::filesystem::path& folder) {
  baselines::LinePlot time_plot;
  time_plot.title = "Cumulative transmit time at " + fixed(r.link_bits_per_second / 1e6, 2) + " Mbit/s";
  time_plot.x_label = "flight percent";
  time_plot.y_label = "log10 seconds";
  const auto add = [&](const std::string& label, std::array<std::uint8_t, 3> colour,
                       const std::vector<Message>& m) {
    baselines::PlotSeries s;
    s.label = label;
    s.colour = colour;
    const auto bytes = cumulative_bytes(m, r.flight_s);
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      s.x.push_back(100.0 * kCheckpoints[i]);
      s.y.push_back(std::log10(std::max(seconds(bytes[i], r.link_bits_per_second), 1e-3)));
    }
    time_plot.series.push_back(std::move(s));
  };
  add("gmm", {200, 30, 30}, r.gmm_paper);
  add("gmm compact", {30, 60, 200}, r.gmm_compact);
  const std::array<std::array<std::uint8_t, 3>, 3> og_colours = {
      {{0, 120, 0}, {60, 170, 60}, {140, 210, 140}}};
  const std::array<std::array<std::uint8_t, 3>, 3> om_colours = {
      {{120, 60, 0}, {180, 110, 40}, {230, 170, 100}}};
  for (std::size_t i = 0; i < r.resolutions.size(); ++i) {
    const auto& res = r.resolutions[i];
    add("og " + res.label, og_colours[std::min<std::size_t>(i, 2)], res.og.messages);
    add("om " + res.label, om_colours[std::min<std::size_t>(i, 2)], res.om.messages);
  }
  baselines::write_line_plot_png(time_plot, folder / "transmit_time.png");

  baselines::LinePlot f1_plot;
  f1_plot.title = "Occupancy F1 against the simulator's ground truth";
  f1_plot.x_label = "voxel edge m";
  f1_plot.y_label = "F1";
  f1_plot.log_x = true;
  baselines::PlotSeries g{"gmm", {200, 30, 30}, {}, {}}, og{"og", {0, 120, 0}, {}, {}},
      om{"om", {180, 110, 40}, {}, {}};
  for (const auto& res : r.resolutions) {
    for (auto* s : {&g, &og, &om}) s->x.push_back(res.resolution);
    g.y.push_back(res.gmm.f1);
    og.y.push_back(res.og.fidelity.f1);
    om.y.push_back(res.om.fidelity.f1);
  }
  f1_plot.series = {g, og, om};
  baselines::write_line_plot_png(f1_plot, folder / "f1_vs_resolution.png");
}

}  // namespace

std::array<std::uint64_t, 4> cumulative_bytes(const std::vector<Message>& messages, double flight_s) {
  std::array<std::uint64_t, 4> out{0, 0, 0, 0};
  for (const Message& m : messages) {
    for (std::size_t i = 0; i < kCheckpoints.size(); ++i) {
      if (m.time_s <= kCheckpoints[i] * flight_s + kTimeEpsilon) out[i] += m.bytes;
    }
  }
  return out;
}

Fidelity score_fidelity(const baselines::VoxelSet& predicted, const baselines::VoxelSet& surface,
                        const baselines::VoxelSet& truth) {
  Fidelity f;
  f.predicted = predicted.size();
  f.truth = truth.size();
  f.on_surface = baselines::score_occupancy(predicted, surface).true_positives;
  f.found = baselines::score_occupancy(predicted, truth).true_positives;
  f.precision = f.predicted > 0 ? static_cast<double>(f.on_surface) / static_cast<double>(f.predicted) : 0.0;
  f.recall = f.truth > 0 ? static_cast<double>(f.found) / static_cast<double>(f.truth) : 0.0;
  f.f1 = f.precision + f.recall > 0.0 ? 2.0 * f.precision * f.recall / (f.precision + f.recall) : 0.0;
  return f;
}

std::string write_mission_report(const MissionResults& r, const std::filesystem::path& folder) {
  using nlohmann::json;
  json robots = json::array();
  for (const auto& s : r.robots)
    robots.push_back({{"id", s.id},
                      {"frames", s.frames},
                      {"frames_skipped", s.frames_skipped},
                      {"keyframes", s.keyframes},
                      {"start_s", s.start_s},
                      {"end_s", s.end_s}});
  json checkpoints_s = json::array(), percent = json::array();
  for (double c : kCheckpoints) {
    checkpoints_s.push_back(c * r.flight_s);
    percent.push_back(static_cast<int>(std::lround(100.0 * c)));
  }
  json gmm = stream_json(r.gmm_paper, r);
  gmm["components"] = r.components;
  const json compact = stream_json(r.gmm_compact, r);
  gmm["bytes_compact"] = compact["bytes"];
  gmm["seconds_compact"] = compact["seconds"];
  gmm["fidelity"] = json::object();
  json og = json::object(), om = json::object(), truth = json::object();
  for (const auto& res : r.resolutions) {
    gmm["fidelity"][res.label] = fidelity_json(res.gmm);
    og[res.label] = stream_json(res.og.messages, r);
    og[res.label]["fidelity"] = fidelity_json(res.og.fidelity);
    og[res.label]["final_map_bytes"] = res.og.final_model_bytes;
    om[res.label] = stream_json(res.om.messages, r);
    om[res.label]["fidelity"] = fidelity_json(res.om.fidelity);
    om[res.label]["final_model_bytes"] = res.om.final_model_bytes;
    om[res.label]["tree"] = res.om.tree;
    om[res.label]["tree_stream_bytes"] = res.om.tree_stream_bytes;
    om[res.label]["occupancy_equals_og"] = res.om.occupancy_equals_og;
    truth[res.label] = {{"surface_voxels", res.surface_voxels}, {"seen_voxels", res.truth_voxels}};
  }
  const json j = {{"mission", r.mission},
                  {"world", r.world},
                  {"flight_s", r.flight_s},
                  {"link_bits_per_second", r.link_bits_per_second},
                  {"checkpoints_percent", percent},
                  {"checkpoints_s", checkpoints_s},
                  {"robots", robots},
                  {"gmm", gmm},
                  {"og", og},
                  {"om", om},
                  {"truth", truth}};
  io::write_file_atomic(folder / "mission_table.json", j.dump(2) + "\n");

  std::ostringstream md;
  md << "Mission " << r.mission << ": " << r.robots.size() << " robots, flight " << fixed(r.flight_s, 1)
     << " s, cumulative map bytes (transmit time at " << fixed(r.link_bits_per_second / 1e6, 2)
     << " Mbit/s), all robots\n\n| | 25 % | 50 % | 75 % | 100 % |\n|---|---|---|---|---|\n";
  md << row("GMM, K = " + std::to_string(r.components) + ", paper form", r.gmm_paper, r);
  md << row("GMM, compact form", r.gmm_compact, r);
  for (const auto& res : r.resolutions) md << row("OG " + res.label + " m", res.og.messages, r);
  for (const auto& res : r.resolutions) md << row("OM " + res.label + " m", res.om.messages, r);
  md << "\nOccupancy fidelity of the final maps against the simulator's ground truth\n\n"
        "| | precision | recall | F1 | occupied voxels |\n|---|---|---|---|---|\n";
  for (const auto& res : r.resolutions) {
    md << fidelity_row("GMM " + res.label + " m", res.gmm);
    md << fidelity_row("OG " + res.label + " m", res.og.fidelity);
    md << fidelity_row("OM " + res.label + " m", res.om.fidelity);
  }
  io::write_file_atomic(folder / "mission_table.md", md.str());
  write_plots(r, folder);
  return md.str();
}

}  // namespace speleo::bench::mission_eval
