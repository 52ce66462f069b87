/// @file explore_merge.cpp
/// @brief speleo-bench explore-merge: parts of a sweep as one (explore_merge.hpp).

#include "explore_merge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "explore_output.hpp"
#include "json_file.hpp"
#include "speleo/explore/time_to_coverage.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::bench {
namespace {

using nlohmann::json;

/// What must be equal in every part for their trials to be one sample.
constexpr const char* kSameFields[] = {"mode",
                                       "world",
                                       "robots",
                                       "duration_s",
                                       "planner_budget",
                                       "frame_rate_hz",
                                       "truth_resolution_m",
                                       "coverage_targets"};

struct Part {
  std::filesystem::path dir;
  json summary;
};

struct Trial {
  json record;                ///< as the part wrote it
  std::filesystem::path csv;  ///< the part's CSV
  std::uint64_t seed = 0;
};

struct Config {
  std::string method, rate;
  json rate_bytes_per_second;
  std::vector<Trial> trials;
};

[[nodiscard]] const json& field(const json& j, const char* key, const std::filesystem::path& file,
                                const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw io::ReadError(file, where + key + ": missing");
  return j.at(key);
}

[[nodiscard]] Part read_part(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "summary.json";
  Part p{dir, read_json_file(file)};
  for (const char* k : kSameFields) (void)field(p.summary, k, file, "");
  if (!field(p.summary, "configurations", file, "").is_array())
    throw io::ReadError(file, "configurations: expected an array");
  return p;
}

/// A trial's time to @p level; nothing when it never reached it.
[[nodiscard]] std::optional<double> level_time(const json& trial, const char* level) {
  const json& t = trial.at("time_to_coverage_s").at(level);
  return t.is_number() ? std::optional<double>(t.get<double>()) : std::nullopt;
}

/// A CSV written by trial_csv() (@p text, read from @p file) back into the curves the plots need (coverage,
/// bytes per robot).
[[nodiscard]] explore::TrialResult parse_trial_csv(const std::string& text,
                                                   const std::filesystem::path& file) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::string cell;
  for (std::istringstream cells(line); std::getline(cells, cell, ',');) header.push_back(cell);
  if (header.size() < 2 || header[0] != "time_s" || header[1] != "coverage")
    throw io::ReadError(file, "header: expected time_s,coverage,...");
  const std::size_t robots = (header.size() - 2) / 5;
  explore::TrialResult r;
  r.sent_bytes.resize(robots);
  r.received_bytes.resize(robots);
  std::size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    std::vector<double> v;
    try {
      for (std::istringstream cells(line); std::getline(cells, cell, ',');) v.push_back(std::stod(cell));
    } catch (const std::exception&) {
      throw io::ReadError(file, "row " + std::to_string(row) + ": not a number");
    }
    if (v.size() != header.size()) throw io::ReadError(file, "row " + std::to_string(row) + ": wrong width");
    r.coverage.push_back({v[0], v[1]});
    for (std::size_t i = 0; i < robots; ++i) {
      r.sent_bytes[i].push_back(v[2 + 5 * i]);
      r.received_bytes[i].push_back(v[3 + 5 * i]);
    }
  }
  if (r.coverage.empty()) throw io::ReadError(file, "no rows");
  return r;
}

/// Adds every trial of @p part to @p configs; false (with @p why) for a repeated method x rate x seed.
[[nodiscard]] bool add_trials(const Part& part,
                              std::map<std::pair<std::string, std::string>, Config>& configs,
                              std::vector<std::pair<std::string, std::string>>& order, std::string& why) {
  const std::filesystem::path file = part.dir / "summary.json";
  for (const json& c : part.summary.at("configurations")) {
    const std::string method = field(c, "method", file, "configurations[].").get<std::string>();
    const std::string rate = field(c, "rate", file, "configurations[].").get<std::string>();
    const auto key = std::make_pair(method, rate);
    if (!configs.count(key)) order.push_back(key);
    Config& config = configs[key];
    config.method = method;
    config.rate = rate;
    config.rate_bytes_per_second = c.value("rate_bytes_per_second", json(nullptr));
    const std::string where = "configurations[" + method + " " + rate + "].trials[].";
    for (const json& t : field(c, "trials", file, "configurations[].")) {
      const auto seed = field(t, "seed", file, where).get<std::uint64_t>();
      (void)field(t, "time_to_coverage_s", file, where);
      for (const Trial& seen : config.trials) {
        if (seen.seed != seed) continue;
        why = file.string() + ": " + method + " " + rate + " seed " + std::to_string(seed) +
              " is in an earlier part too";
        return false;
      }
      config.trials.push_back({t, part.dir / field(t, "csv", file, where).get<std::string>(), seed});
    }
  }
  return true;
}

/// Two-sided exact binomial sign test: the chance, with no difference between the methods (each pair's
/// sign a fair coin), of a split at least as uneven as @p faster of @p n (ties left out of @p n).
[[nodiscard]] double sign_test_p(std::size_t faster, std::size_t n) {
  if (n == 0) return 1.0;
  const std::size_t k = std::max(faster, n - faster);
  if (2 * k == n) return 1.0;  // an even split: every pattern is at least as uneven
  double tail = 0.0;           // P(X >= k), X ~ Binomial(n, 1/2), each term from logs
  for (std::size_t i = k; i <= n; ++i) {
    const double log_c = std::lgamma(static_cast<double>(n) + 1.0) -
                         std::lgamma(static_cast<double>(i) + 1.0) -
                         std::lgamma(static_cast<double>(n - i) + 1.0);
    tail += std::exp(log_c - static_cast<double>(n) * std::log(2.0));
  }
  return std::min(1.0, 2.0 * tail);
}

/// {"25": {"mean", "ci95", "pairs", "gmm_faster", "ties", "sign_test_p"}, ...} over the seeds both methods
/// ran.
[[nodiscard]] json paired(const Config& gmm, const Config& og, double duration) {
  json out = json::object();
  for (const char* level : kCoverageLevelKeys) {
    std::vector<std::optional<double>> diffs;
    std::size_t faster = 0, ties = 0;
    for (const Trial& g : gmm.trials) {
      for (const Trial& o : og.trials) {
        if (o.seed != g.seed) continue;
        const double d =
            level_time(g.record, level).value_or(duration) - level_time(o.record, level).value_or(duration);
        diffs.push_back(d);
        faster += d < 0.0 ? 1 : 0;
        ties += d == 0.0 ? 1 : 0;
      }
    }
    if (diffs.empty()) return json(nullptr);
    const explore::LevelSummary s = explore::summarise(diffs, duration);
    out[level] = {{"mean", s.mean},        {"ci95", s.ci95 ? json(*s.ci95) : json(nullptr)},
                  {"pairs", diffs.size()}, {"gmm_faster", faster},
                  {"ties", ties},          {"sign_test_p", sign_test_p(faster, diffs.size() - ties)}};
  }
  return out;
}

[[nodiscard]] json collisions(const std::vector<Trial>& trials) {
  std::size_t cave = 0, robot = 0, cylinder = 0, touching = 0;
  for (const Trial& t : trials) {
    const std::size_t c = t.record.value("cave_collisions", 0u), r = t.record.value("robot_collisions", 0u);
    cave += c;
    robot += r;
    cylinder += t.record.value("cylinder_violations", 0u);
    touching += c + r > 0 ? 1 : 0;
  }
  return {{"trials_with_contact", touching},
          {"cave_steps", cave},
          {"robot_steps", robot},
          {"cylinder_violation_steps", cylinder}};
}

/// The first part's value of each field the parts must share, or why they do not.
[[nodiscard]] std::optional<std::string> differing_field(const std::vector<Part>& parts) {
  for (const Part& p : parts) {
    for (const char* k : kSameFields) {
      if (p.summary.at(k) == parts.front().summary.at(k)) continue;
      return (p.dir / "summary.json").string() + ": " + k + " is " + p.summary.at(k).dump() + ", " +
             (parts.front().dir / "summary.json").string() + " has " + parts.front().summary.at(k).dump();
    }
  }
  return std::nullopt;
}

}  // namespace

int run_explore_merge(const ExploreMergeOptions& options) {
  if (options.inputs.empty()) {
    std::cerr << "speleo-bench explore-merge: give at least one input folder\n";
    return 2;
  }
  std::vector<Part> parts;
  for (const auto& dir : options.inputs) parts.push_back(read_part(dir));
  if (const auto why = differing_field(parts)) {
    std::cerr << "speleo-bench explore-merge: " << *why << ": parts must agree\n";
    return 2;
  }
  std::map<std::pair<std::string, std::string>, Config> configs;
  std::vector<std::pair<std::string, std::string>> order;
  json merged_from = json::array();
  for (const Part& p : parts) {
    if (std::string why; !add_trials(p, configs, order, why)) {
      std::cerr << "speleo-bench explore-merge: " << why << "\n";
      return 2;
    }
    merged_from.push_back({{"folder", p.dir.string()},
                           {"seed", p.summary.value("seed", json(nullptr))},
                           {"trials", p.summary.value("trials", json(nullptr))},
                           {"machine", p.summary.value("machine", json(nullptr))}});
  }
  const json& first = parts.front().summary;
  const double duration = first.at("duration_s").get<double>();
  std::filesystem::create_directories(options.output / "trials");
  std::filesystem::create_directories(options.output / "plots");

  json ttc = json::object(), list = json::array();
  std::vector<baselines::PlotSeries> means;
  for (const auto& key : order) {
    Config& c = configs.at(key);
    std::sort(c.trials.begin(), c.trials.end(),
              [](const Trial& a, const Trial& b) { return a.seed < b.seed; });
    json trials = json::array(), levels = json::object(), reached = json::object();
    std::vector<explore::TrialResult> curves;
    for (std::size_t k = 0; k < c.trials.size(); ++k) {
      Trial& t = c.trials[k];
      const std::string name = trial_csv_name(c.method, c.rate, static_cast<int>(k + 1));
      const std::string csv = io::read_file(t.csv);
      io::write_file_atomic(options.output / "trials" / name, csv);
      curves.push_back(parse_trial_csv(csv, t.csv));
      json record = t.record;
      record["csv"] = "trials/" + name;
      record["merged_from_csv"] = t.csv.string();
      trials.push_back(std::move(record));
    }
    for (const char* level : kCoverageLevelKeys) {
      std::vector<std::optional<double>> times;
      for (const Trial& t : c.trials) times.push_back(level_time(t.record, level));
      const explore::LevelSummary s = explore::summarise(times, duration);
      levels[level] = {{"mean", s.mean}, {"ci95", s.ci95 ? json(*s.ci95) : json(nullptr)}};
      reached[level] = s.reached;
    }
    ttc[c.method][c.rate] = levels;
    list.push_back({{"method", c.method},
                    {"rate", c.rate},
                    {"rate_bytes_per_second", c.rate_bytes_per_second},
                    {"trials_reaching_level", reached},
                    {"collisions", collisions(c.trials)},
                    {"trials", trials}});
    write_explore_plots(options.output / "plots", c.method, c.rate, curves, means);
  }
  write_mean_plot(options.output / "plots", means);

  json pairs = json::object();
  for (const auto& [key, c] : configs) {
    if (key.first != "gmm" || !configs.count({"og", key.second})) continue;
    pairs[key.second] = paired(c, configs.at({"og", key.second}), duration);
  }
  json summary = json::object();
  for (const char* k : {"benchmark", "unreached_counted_as"}) summary[k] = first.value(k, json(nullptr));
  for (const char* k : kSameFields) summary[k] = first.at(k);
  summary["merged_from"] = merged_from;
  summary["paired_gmm_minus_og"] = pairs;
  summary["configurations"] = list;
  io::write_file_atomic(options.output / "time_to_coverage.json", ttc.dump(2) + "\n");
  io::write_file_atomic(options.output / "summary.json", summary.dump(2) + "\n");
  std::cout << ttc.dump(2) << "\npaired GMM - OG: " << pairs.dump(2) << "\n";
  return 0;
}

}  // namespace speleo::bench
