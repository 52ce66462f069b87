/// @file keyframe_commands.cpp
/// @brief publish-keyframes and receive-keyframes: the keyframe path over real DDS.

#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "commands.hpp"
#include "speleo/robot_agent/keyframe_publisher.hpp"
#include "speleo/robot_agent/keyframe_subscriber.hpp"
#include "wire_counter.hpp"

namespace speleo::probe {

using robot_agent::KeyframePublisher;
using robot_agent::KeyframeSubscriber;

namespace {

[[nodiscard]] nlohmann::json latency_summary(const std::vector<double>& ms) {
  double sum = 0.0;
  for (double v : ms) sum += v;
  return {{"count", ms.size()},        {"min", quantile(ms, 0.0)},
          {"p50", quantile(ms, 0.5)},  {"p90", quantile(ms, 0.9)},
          {"p99", quantile(ms, 0.99)}, {"p999", quantile(ms, 0.999)},
          {"max", quantile(ms, 1.0)},  {"mean", ms.empty() ? 0.0 : sum / static_cast<double>(ms.size())}};
}

[[nodiscard]] nlohmann::json tally_json(const WireTally& t) {
  return {{"datagrams", t.datagrams},   {"rtps_bytes", t.rtps_bytes},
          {"ip_bytes", t.ip_bytes},     {"payload_bytes", t.payload_bytes},
          {"data", t.data_submessages}, {"data_frag", t.data_frag_submessages},
          {"heartbeats", t.heartbeats}, {"gaps", t.gaps}};
}

[[nodiscard]] nlohmann::json wire_report(const WireCounter& wire) {
  nlohmann::json windows = nlohmann::json::array();
  for (const WireTally& t : wire.windows()) windows.push_back(tally_json(t));
  const WireTally total = wire.total();
  nlohmann::json arrivals = nlohmann::json::array();  // [t_ms, ip_bytes, payload_bytes]
  for (const WireCounter::Arrival& a : wire.arrivals())
    arrivals.push_back({a.t_ms, a.tally.ip_bytes, a.tally.payload_bytes});
  nlohmann::json j = {{"window_ms", wire.window().count()},
                      {"active_s", wire.active_s()},
                      {"windows", windows},
                      {"total", tally_json(total)},
                      {"builtin_datagrams", total.builtin_datagrams},
                      {"builtin_bytes", total.builtin_bytes},
                      {"udp_ip_header_bytes_per_datagram", kUdpIpHeaderBytes},
                      {"arrivals", arrivals}};
  return j;
}

/// While it lives, every file write of this process past @p bytes fails with EFBIG (SIGXFSZ ignored): the
/// outbox's disk is full, or read-only at 0.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    std::signal(SIGXFSZ, SIG_IGN);
    if (::getrlimit(RLIMIT_FSIZE, &old_) != 0) throw std::runtime_error("getrlimit failed");
    rlimit limit = old_;
    limit.rlim_cur = bytes;
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) throw std::runtime_error("setrlimit failed");
  }
  ~FileSizeLimit() { (void)::setrlimit(RLIMIT_FSIZE, &old_); }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
};

/// The limit --outbox-fault puts on publishing keyframe @p index, if any.
[[nodiscard]] std::optional<rlim_t> fault_limit(const PublishKeyframesOptions& o, std::size_t index,
                                                std::optional<rlim_t>& full_at) {
  if (o.outbox_fault.empty() || index < o.outbox_fault_after) return std::nullopt;
  if (o.outbox_fault == "read-only") return 0;
  if (!full_at) full_at = static_cast<rlim_t>(std::filesystem::file_size(o.outbox));  // full from here
  return full_at;
}

}  // namespace

int publish_keyframes(const PublishKeyframesOptions& o) {
  const std::vector<gmm::KeyframeGmm> keyframes = synthetic_keyframes(o.count, o.components);
  std::ofstream dump;
  if (!o.dump.empty()) dump.open(o.dump, std::ios::trunc);

  qos::ParticipantOptions part = participant_options(o.common, "probe-keyframe-pub");
  std::optional<qos::LinkPacerOptions> pacing;
  qos::WireCost wire_cost;
  if (o.link_budget_bytes > 0) {
    qos::LinkBudget budget;
    budget.bytes_per_period = o.link_budget_bytes;
    budget.period_ms = o.link_budget_period_ms;
    budget.mtu_bytes = o.link_mtu_bytes;
    part.link_budget = budget;
    if (o.pace) {
      // The pacer holds the budget; the flow controller stays as a hard bound above it (1 s period, so a
      // sample is never cut to a 100 ms budget's size and its period stretch costs ~1 %, not 4-33 %).
      qos::LinkBudget::Pacing p;
      p.controller_factor = o.fc_factor;
      p.jitter_margin_ms = static_cast<std::uint64_t>(std::llround(o.pace_jitter_ms));
      p.shape_datagrams = o.shape;
      p.datagram_mtu_bytes = o.shape_mtu;
      part.link_budget->pacing = p;
      pacing = qos::pacer_options(*part.link_budget);
      wire_cost = qos::wire_cost(*part.link_budget);
    }
  }
  qos::Participant participant(part);
  robot_agent::KeyframePublisherOptions popt;
  popt.robot_id = o.common.robot_id;
  popt.encoding.compact = o.compact;
  popt.use_link_budget = o.link_budget_bytes > 0;
  popt.pacing = pacing;
  popt.wire_cost = wire_cost;
  popt.outbox = o.outbox;
  KeyframePublisher publisher(participant, popt);
  if (!o.started.empty()) write_file_atomically(o.started, "{}");

  nlohmann::json report = {{"role", "publish-keyframes"}, {"transport", o.common.transport}};
  if (o.wait_readers > 0 && !publisher.wait_for_readers(o.wait_readers, seconds(o.wait_s))) {
    report["error"] = "no reader matched in time";
    std::cout << report.dump() << std::endl;
    return 1;
  }
  const auto period = o.rate_hz > 0 ? std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate_hz))
                                    : std::chrono::nanoseconds(0);
  auto next = std::chrono::steady_clock::now();
  std::optional<rlim_t> full_at;
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    if (period.count() > 0) {
      std::this_thread::sleep_until(next);  // pacing the publisher, not waiting for luck
      next += period;
    }
    const speleo::Keyframe msg = idl::to_message(
        keyframes[i], {o.common.robot_id, publisher.next_sequence_number(), now_ns()}, popt.encoding);
    bool handed_out = false;
    if (const std::optional<rlim_t> limit = fault_limit(o, i, full_at)) {
      const FileSizeLimit fault(*limit);
      handed_out = publisher.publish_message(msg);
    } else {
      handed_out = publisher.publish_message(msg);
    }
    if (handed_out && dump.is_open()) append_dump_line(dump, msg);
  }
  if (dump.is_open()) dump.close();
  const bool acked = o.wait_readers == 0 || publisher.wait_for_acknowledgments(seconds(o.wait_s));
  const robot_agent::KeyframePublisherStats s = publisher.stats();
  report["written"] = s.keyframes_published;
  report["replayed"] = s.replayed;
  report["outbox_failures"] = s.outbox_failures;
  report["outbox_holds"] = s.outbox_holds;
  report["held"] = s.held;
  report["bytes"] = s.bytes_published;
  report["write_failures"] = s.write_failures;
  report["acknowledged"] = acked;
  report["link_budget_bytes"] = o.link_budget_bytes;
  report["link_budget_period_ms"] = o.link_budget_period_ms;
  report["link_mtu_bytes"] = o.link_mtu_bytes;
  if (part.link_budget)
    report["flow_controller_bytes_per_period"] =
        qos::make_flow_controller(*part.link_budget)->max_bytes_per_period;
  report["paced"] = pacing.has_value();
  report["paced_wire_bytes"] = s.paced_wire_bytes;
  report["shaped"] = s.shaped;
  if (participant.shaper() != nullptr) {
    const qos::LinkShaperStats sh = participant.shaper()->stats();
    report["shaper"] = {{"datagrams", sh.datagrams},
                        {"ip_bytes", sh.ip_bytes},
                        {"max_backlog_bytes", sh.max_backlog_bytes},
                        {"send_failures", sh.send_failures}};
  }
  report["matched_readers"] = s.events.matched_readers;
  if (!o.ready.empty()) write_file_atomically(o.ready, report.dump());
  if (o.hold_s > 0) report["stopped_by_signal"] = wait_for_stop_signal(seconds(o.hold_s));
  std::cout << report.dump() << std::endl;
  return s.write_failures == 0 && acked ? 0 : 1;
}

int receive_keyframes(const ReceiveKeyframesOptions& o) {
  std::mutex mutex;
  std::vector<double> latencies_ms;
  std::ofstream dump;
  if (!o.dump.empty()) dump.open(o.dump, std::ios::trunc);
  const auto handler = [&](const idl::ReceivedKeyframe& kf, const speleo::Keyframe& raw) {
    const double latency_ms =
        static_cast<double>(static_cast<std::int64_t>(now_ns() - kf.header.stamp_ns)) / 1e6;
    const std::lock_guard lock(mutex);
    latencies_ms.push_back(latency_ms);
    if (dump.is_open()) append_dump_line(dump, raw);
  };

  qos::ParticipantOptions part = participant_options(o.common, "probe-keyframe-sub");
  const auto wire = std::make_shared<WireCounter>(
      std::chrono::milliseconds(static_cast<std::int64_t>(std::llround(o.window_ms))));
  if (o.count_wire) {
    if (part.transport.kind != qos::TransportKind::kUdp)
      throw std::invalid_argument("--count-wire needs --transport udp");
    part.wrap_udp_transport = [wire](auto udp) { return counting_transport(std::move(udp), wire); };
  }
  qos::Participant participant(part);
  KeyframeSubscriber subscriber(participant, {}, handler);
  const auto all_in = [&](const robot_agent::KeyframeSubscriberStats& s) { return s.received >= o.expect; };
  const bool complete = subscriber.wait_for(all_in, seconds(o.timeout_s));

  nlohmann::json report = {
      {"role", "receive-keyframes"}, {"transport", o.common.transport}, {"complete", complete}};
  bool lost_ok = true;
  if (o.until_writer_lost && complete) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool lost = subscriber.wait_for(
        [](const robot_agent::KeyframeSubscriberStats& s) {
          return s.events.liveliness_lost_total > 0 ||
                 (s.events.matched_total > 0 && s.events.matched_writers == 0);
        },
        seconds(o.lost_timeout_s));
    const robot_agent::KeyframeSubscriberStats s = subscriber.stats();
    report["writer_lost"] = lost;
    report["lost_noticed_at_ms"] = now_ns() / 1000000;
    report["lost_wait_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    report["lost_via"] = s.events.liveliness_lost_total > 0 ? "liveliness" : (lost ? "unmatched" : "none");
    lost_ok = lost;
  }
  const robot_agent::KeyframeSubscriberStats s = subscriber.stats();
  if (dump.is_open()) {
    const std::lock_guard lock(mutex);
    dump.close();
  }
  report["received"] = s.received;
  report["accepted"] = s.accepted;
  report["rejected"] = s.rejected;
  report["sequence_gaps"] = s.sequence_gaps;
  report["samples_lost"] = s.events.samples_lost;
  report["matched_writers"] = s.events.matched_writers;
  {
    const std::lock_guard lock(mutex);
    report["latency_ms"] = {{"p50", quantile(latencies_ms, 0.5)},
                            {"p99", quantile(latencies_ms, 0.99)},
                            {"max", quantile(latencies_ms, 1.0)},
                            {"count", latencies_ms.size()}};
  }
  std::cout << report.dump() << std::endl;
  if (!o.report.empty()) {
    nlohmann::json full = report;
    {
      const std::lock_guard lock(mutex);
      full["latency_ms"] = latency_summary(latencies_ms);
    }
    if (o.count_wire) full["wire"] = wire_report(*wire);
    write_file_atomically(o.report, full.dump(1) + "\n");
  }
  return complete && lost_ok && s.rejected == 0 ? 0 : 1;
}

}  // namespace speleo::probe
