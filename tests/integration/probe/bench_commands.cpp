/// @file bench_commands.cpp
/// @brief bench-latency and bench-throughput: the keyframe path measured between two real processes (this
/// program's receive-keyframes and publish-keyframes), with the machine's load during each run recorded
/// beside the numbers. One results file per benchmark.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "../child_process.hpp"
#include "commands.hpp"

namespace speleo::probe {
namespace {

using test::ChildProcess;

/// Busy and total jiffies of the whole machine (/proc/stat "cpu" line).
struct CpuTicks {
  double busy = 0.0, total = 0.0;
};

[[nodiscard]] CpuTicks cpu_ticks() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  in >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
  const double busy = user + nice + system + irq + softirq + steal;
  return {busy, busy + idle + iowait};
}

[[nodiscard]] std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

[[nodiscard]] std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

[[nodiscard]] std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

[[nodiscard]] nlohmann::json machine() {
  return {{"cpu", cpu_model()}, {"online_cpus", sysconf(_SC_NPROCESSORS_ONLN)}};
}

/// What one publisher/receiver pair reported, and the machine's state around it.
struct PairRun {
  nlohmann::json receiver, publisher, conditions;
  bool ok = false;
};

[[nodiscard]] std::string self_exe() {
  return std::filesystem::read_symlink("/proc/self/exe").string();
}

PairRun run_pair(const BenchOptions& o, const std::string& transport, std::uint32_t domain,
                 const std::vector<std::string>& recv_extra, const std::vector<std::string>& pub_extra,
                 double timeout_s) {
  const std::filesystem::path dir =
      o.work_dir / ("speleo-dds-bench-" + std::to_string(getpid()) + "-" + transport);
  std::filesystem::create_directories(dir);
  const std::string exe = self_exe();
  const std::vector<std::string> common = {"--domain", std::to_string(domain), "--transport", transport};
  std::vector<std::string> recv = {exe, "receive-keyframes"};
  recv.insert(recv.end(), common.begin(), common.end());
  recv.insert(recv.end(), {"--expect", std::to_string(o.count), "--timeout-s", std::to_string(timeout_s),
                           "--report", (dir / "receiver.json").string()});
  recv.insert(recv.end(), recv_extra.begin(), recv_extra.end());
  std::vector<std::string> pub = {exe, "publish-keyframes"};
  pub.insert(pub.end(), common.begin(), common.end());
  pub.insert(pub.end(),
             {"--count", std::to_string(o.count), "--components", std::to_string(o.components), "--rate-hz",
              std::to_string(o.rate_hz), "--wait-readers", "1", "--wait-s", std::to_string(timeout_s)});
  pub.insert(pub.end(), pub_extra.begin(), pub_extra.end());

  PairRun run;
  const std::string load_before = first_line("/proc/loadavg");
  const CpuTicks t0 = cpu_ticks();
  const auto w0 = std::chrono::steady_clock::now();
  ChildProcess receiver(recv, dir / "receiver.log");
  ChildProcess publisher(pub, dir / "publisher.log");
  const auto limit = std::chrono::milliseconds(static_cast<std::int64_t>(1000 * (timeout_s + 20)));
  const std::optional<int> pub_code = publisher.wait(limit);
  const std::optional<int> recv_code = receiver.wait(limit);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const CpuTicks t1 = cpu_ticks();
  run.conditions = {{"loadavg_before", load_before},
                    {"loadavg_after", first_line("/proc/loadavg")},
                    {"machine_cpu_busy_share", (t1.busy - t0.busy) / std::max(1.0, t1.total - t0.total)},
                    {"wall_s", wall_s}};
  run.publisher = nlohmann::json::parse(publisher.last_line(), nullptr, false);
  if (std::filesystem::exists(dir / "receiver.json")) {
    std::ifstream in(dir / "receiver.json");
    run.receiver = nlohmann::json::parse(in, nullptr, false);
  }
  run.ok = pub_code == 0 && recv_code == 0 && run.receiver.is_object();
  if (!run.ok) {
    std::cerr << "bench: " << transport << " run failed (publisher " << pub_code.value_or(-1) << ", receiver "
              << recv_code.value_or(-1) << ")\n"
              << publisher.output() << receiver.output();
  } else {
    std::filesystem::remove_all(dir);
  }
  return run;
}

void write_results(const BenchOptions& o, const nlohmann::json& results) {
  if (o.output.has_parent_path()) std::filesystem::create_directories(o.output.parent_path());
  write_file_atomically(o.output, results.dump(2) + "\n");
  std::cout << "bench: wrote " << o.output.string() << '\n';
}

/// Sums of [t_ms, ip_bytes, payload_bytes] arrivals per window of @p window_ms; complete windows only
/// (the last, partial one is dropped).
[[nodiscard]] std::vector<std::array<double, 2>> windows_of(const nlohmann::json& arrivals,
                                                            double window_ms) {
  std::vector<std::array<double, 2>> w;
  if (arrivals.empty()) return w;
  const double end_ms = arrivals.back()[0].get<double>();
  const auto complete = static_cast<std::size_t>(std::floor(end_ms / window_ms));
  w.assign(complete, {0.0, 0.0});
  for (const auto& a : arrivals) {
    const auto i = static_cast<std::size_t>(a[0].get<double>() / window_ms);
    if (i < complete) {
      w[i][0] += a[1].get<double>();
      w[i][1] += a[2].get<double>();
    }
  }
  return w;
}

[[nodiscard]] nlohmann::json window_stats(const std::vector<std::array<double, 2>>& w, double window_ms,
                                          double budget_bps, std::size_t column) {
  nlohmann::json j = {{"windows", w.size()}};
  if (w.empty()) return j;
  double lo = 1e300, hi = 0.0, sum = 0.0;
  std::size_t above = 0;
  for (const auto& x : w) {
    const double ratio = x[column] / (window_ms / 1000.0) / budget_bps;
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
    sum += x[column];
    above += ratio > 1.0 ? 1 : 0;
  }
  j["min_ratio"] = lo;
  j["max_ratio"] = hi;
  j["whole_ratio"] = sum / (static_cast<double>(w.size()) * window_ms / 1000.0) / budget_bps;
  j["windows_above_budget"] = above;
  return j;
}

/// The most bytes (column @p column of [t_ms, ip_bytes, payload_bytes]) that arrived within any window of
/// @p window_ms (sliding: every window that starts at an arrival, i.e. the maximum over all windows).
/// The most bytes (column) in any window of window_ms ending at an arrival, and when that window ends.
[[nodiscard]] std::pair<double, double> sliding_max_at(const nlohmann::json& arrivals, double window_ms,
                                                       std::size_t column) {
  double best = 0.0, sum = 0.0, at = 0.0;
  std::size_t lo = 0;
  for (std::size_t hi = 0; hi < arrivals.size(); ++hi) {
    sum += arrivals[hi][column].get<double>();
    while (arrivals[hi][0].get<double>() - arrivals[lo][0].get<double>() >= window_ms)
      sum -= arrivals[lo++][column].get<double>();
    if (sum > best) {
      best = sum;
      at = arrivals[hi][0].get<double>();
    }
  }
  return {best, at};
}

[[nodiscard]] double sliding_max(const nlohmann::json& arrivals, double window_ms, std::size_t column) {
  return sliding_max_at(arrivals, window_ms, column).first;
}

}  // namespace

int bench_latency(const BenchOptions& o) {
  nlohmann::json results = {
      {"benchmark", "keyframe_latency"},
      {"date_utc", utc_now()},
      {"machine", machine()},
      {"method",
       "speleo-dds-probe publish-keyframes -> receive-keyframes, two processes on this host; latency = "
       "receiver's system clock at the listener (after validation) minus the publisher's stamp_ns taken "
       "just before DataWriter::write; synchronous reliable keyframe writer, no flow controller"},
      {"config",
       {{"count", o.count},
        {"components", o.components},
        {"rate_hz", o.rate_hz},
        {"domain_id", o.domain_id}}},
      {"target", {{"p99_ms_at_most", 5.0}}}};
  bool all_ok = true;
  bool all_met = true;
  std::uint32_t domain = o.domain_id;
  for (const std::string& t : o.transports) {
    const double timeout_s = static_cast<double>(o.count) / std::max(1.0, o.rate_hz) + 30.0;
    const PairRun run = run_pair(o, t, domain++, {}, {}, timeout_s);
    nlohmann::json r = {{"ok", run.ok}, {"conditions", run.conditions}};
    if (run.ok) {
      r["latency_ms"] = run.receiver["latency_ms"];
      r["received"] = run.receiver["received"];
      r["sequence_gaps"] = run.receiver["sequence_gaps"];
      r["bytes_per_keyframe"] =
          run.publisher["bytes"].get<double>() / std::max(1.0, run.publisher["written"].get<double>());
      const bool met = run.receiver["latency_ms"]["p99"].get<double>() <= 5.0;
      r["target_met"] = met;
      all_met = all_met && met;
    }
    all_ok = all_ok && run.ok;
    results["transports"][t] = r;
    std::cout << t << ": " << r.dump() << '\n';
  }
  results["target_met"] = all_ok && all_met;
  write_results(o, results);
  return all_ok ? 0 : 1;
}

int bench_throughput(const BenchOptions& o) {
  const double budget_bps =
      static_cast<double>(o.link_budget_bytes) * 1000.0 / static_cast<double>(o.link_budget_period_ms);
  nlohmann::json results = {
      {"benchmark", "keyframe_throughput_under_link_budget"},
      {"date_utc", utc_now()},
      {"machine", machine()},
      {"method",
       "speleo-dds-probe publish-keyframes (all keyframes written at once: a saturating publisher) through "
       "the link-budget flow controller -> receive-keyframes, whose UDP transport is wrapped in a counting "
       "ChainingTransport. Counted: every datagram carrying the keyframe writer's traffic (DATA, DATA_FRAG, "
       "HEARTBEAT, GAP of a user writer), from its arrival; discovery and liveliness datagrams excluded. "
       "ip_bytes = datagram (RTPS header and submessages) + 28 B UDP/IPv4 headers; payload = serialized "
       "samples only. Windows start at the first such datagram; the last, partial window is dropped."},
      {"config",
       {{"count", o.count},
        {"components", o.components},
        {"link_budget_bytes_per_period", o.link_budget_bytes},
        {"link_budget_period_ms", o.link_budget_period_ms},
        {"link_mtu_bytes", o.link_mtu_bytes},
        {"budget_bytes_per_s", budget_bps},
        {"pace", o.pace},
        {"fc_factor", o.fc_factor},
        {"pace_jitter_ms", o.pace_jitter_ms},
        {"shape", o.shape},
        {"shape_mtu", o.shape_mtu},
        {"window_ms", o.window_ms},
        {"domain_id", o.domain_id}}},
      {"target", "every window and the whole run: ip_bytes within 5 % below the budget, never above"}};
  bool all_ok = true;
  bool all_met = true;
  std::uint32_t domain = o.domain_id;
  for (const std::string& t : o.transports) {
    if (t != "udp") throw std::invalid_argument("bench-throughput counts UDP datagrams: --transports udp");
    // ~ 4.1 KB per K = 100 keyframe at budget_bps, with margin.
    const double timeout_s = static_cast<double>(o.count) * 6000.0 / budget_bps + 30.0;
    std::vector<std::string> pub_extra = {"--link-budget-bytes",     std::to_string(o.link_budget_bytes),
                                          "--link-budget-period-ms", std::to_string(o.link_budget_period_ms),
                                          "--link-mtu-bytes",        std::to_string(o.link_mtu_bytes)};
    if (o.pace)
      pub_extra.insert(pub_extra.end(), {"--pace", "--fc-factor", std::to_string(o.fc_factor),
                                         "--pace-jitter-ms", std::to_string(o.pace_jitter_ms)});
    if (o.pace && o.shape)
      pub_extra.insert(pub_extra.end(), {"--shape", "--shape-mtu", std::to_string(o.shape_mtu)});
    const PairRun run = run_pair(o, t, domain++, {"--count-wire", "--window-ms", std::to_string(o.window_ms)},
                                 pub_extra, timeout_s);
    nlohmann::json r = {{"ok", run.ok}, {"conditions", run.conditions}};
    if (run.ok) {
      const nlohmann::json& wire = run.receiver["wire"];
      const auto w = windows_of(wire["arrivals"], o.window_ms);
      const auto wp = windows_of(wire["arrivals"], static_cast<double>(o.link_budget_period_ms));
      r["received"] = run.receiver["received"];
      r["sequence_gaps"] = run.receiver["sequence_gaps"];
      r["bytes_per_keyframe"] =
          run.publisher["bytes"].get<double>() / std::max(1.0, run.publisher["written"].get<double>());
      r["active_s"] = wire["active_s"];
      r["flow_controller_bytes_per_period"] = run.publisher["flow_controller_bytes_per_period"];
      r["total"] = wire["total"];
      r["publisher"] = run.publisher;
      r["ip"] = window_stats(w, o.window_ms, budget_bps, 0);
      r["payload"] = window_stats(w, o.window_ms, budget_bps, 1);
      r["ip_sliding_max_ratio"] =
          sliding_max(wire["arrivals"], o.window_ms, 1) / (o.window_ms / 1000.0) / budget_bps;
      r["ip_sliding_max_ends_at_ms"] = sliding_max_at(wire["arrivals"], o.window_ms, 1).second;
      r["payload_sliding_max_ratio"] =
          sliding_max(wire["arrivals"], o.window_ms, 2) / (o.window_ms / 1000.0) / budget_bps;
      r["ip_per_budget_period"] =
          window_stats(wp, static_cast<double>(o.link_budget_period_ms), budget_bps, 0);
      nlohmann::json per_window = nlohmann::json::array();
      for (const auto& x : w) per_window.push_back({x[0], x[1]});
      r["windows_ip_payload_bytes"] = per_window;
      const nlohmann::json& ip = r["ip"];
      const bool met = !w.empty() && ip["max_ratio"].get<double>() <= 1.0 &&
                       r["ip_sliding_max_ratio"].get<double>() <= 1.0 &&
                       ip["min_ratio"].get<double>() >= 0.95 && ip["whole_ratio"].get<double>() >= 0.95;
      r["target_met"] = met;
      all_met = all_met && met;
    }
    all_ok = all_ok && run.ok;
    results["transports"][t] = r;
    nlohmann::json brief = r;
    brief.erase("windows_ip_payload_bytes");
    std::cout << t << ": " << brief.dump() << '\n';
  }
  results["target_met"] = all_ok && all_met;
  write_results(o, results);
  return all_ok ? 0 : 1;
}

}  // namespace speleo::probe
