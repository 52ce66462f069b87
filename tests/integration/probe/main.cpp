/// @file main.cpp
/// @brief speleo-dds-probe: small real DDS publishers and subscribers for the integration tests.

#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace {

void add_common(CLI::App& app, speleo::probe::CommonOptions& c) {
  app.add_option("--domain", c.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--transport", c.transport, "udp or shm")->check(CLI::IsMember({"udp", "shm"}));
  app.add_option("--robot-id", c.robot_id, "robot id (the keyframe key)");
}

}  // namespace

int main(int argc, char** argv) {
  speleo::probe::block_stop_signals();  // before any DDS thread exists, so all inherit the mask
  CLI::App app{"speleo-dds-probe: DDS test publishers and subscribers (prints JSON)"};
  app.require_subcommand(1);

  speleo::probe::PublishKeyframesOptions pk;
  CLI::App* pub = app.add_subcommand("publish-keyframes", "publish synthetic keyframes");
  add_common(*pub, pk.common);
  pub->add_option("--count", pk.count);
  pub->add_option("--components", pk.components);
  pub->add_flag("--compact", pk.compact, "also send the compact encoding");
  pub->add_option("--rate-hz", pk.rate_hz, "0 = as fast as possible");
  pub->add_option("--wait-readers", pk.wait_readers);
  pub->add_option("--wait-s", pk.wait_s);
  pub->add_option("--dump", pk.dump);
  pub->add_option("--ready-file", pk.ready);
  pub->add_option("--started-file", pk.started,
                  "written once the publisher exists (an outbox's replay queued)");
  pub->add_option("--outbox", pk.outbox, "the robot's durable outbox: replayed at start, appended to");
  pub->add_option("--outbox-fault", pk.outbox_fault, "full (appends fail) or read-only (nothing is written)")
      ->check(CLI::IsMember({"full", "read-only"}));
  pub->add_option("--outbox-fault-after", pk.outbox_fault_after, "keyframes published before the fault");
  pub->add_option("--hold-s", pk.hold_s);
  pub->add_option("--link-budget-bytes", pk.link_budget_bytes, "0 = no flow controller");
  pub->add_option("--link-budget-period-ms", pk.link_budget_period_ms);
  pub->add_option("--link-mtu-bytes", pk.link_mtu_bytes, "0 = Fast DDS defaults");
  pub->add_flag("--pace", pk.pace, "pace writes with a LinkPacer; flow controller as a bound above");
  pub->add_option("--fc-factor", pk.fc_factor)->check(CLI::Range(1.0, 4.0));
  pub->add_option("--pace-jitter-ms", pk.pace_jitter_ms)->check(CLI::Range(0.0, 500.0));
  pub->add_flag("--shape", pk.shape, "with --pace: shape the writer's datagrams (qos::LinkShaper)");
  pub->add_option("--shape-mtu", pk.shape_mtu)->check(CLI::Range(576, 9000));

  speleo::probe::ReceiveKeyframesOptions rk;
  CLI::App* sub = app.add_subcommand("receive-keyframes", "receive and validate keyframes");
  add_common(*sub, rk.common);
  sub->add_option("--expect", rk.expect);
  sub->add_option("--timeout-s", rk.timeout_s);
  sub->add_option("--dump", rk.dump);
  sub->add_flag("--until-writer-lost", rk.until_writer_lost);
  sub->add_option("--lost-timeout-s", rk.lost_timeout_s);
  sub->add_option("--report", rk.report, "write the full report (JSON) here");
  sub->add_flag("--count-wire", rk.count_wire, "UDP: count user-traffic datagrams per window");
  sub->add_option("--window-ms", rk.window_ms)->check(CLI::PositiveNumber);

  speleo::probe::BenchOptions bl;
  CLI::App* blat = app.add_subcommand("bench-latency", "keyframe latency, publisher -> receiver processes");
  speleo::probe::BenchOptions bt;
  bt.count = 150;
  bt.rate_hz = 0.0;
  bt.transports = {"udp"};
  CLI::App* bthr = app.add_subcommand("bench-throughput", "keyframe throughput under the link budget");
  for (auto [cmd, b] : {std::pair{blat, &bl}, std::pair{bthr, &bt}}) {
    cmd->add_option("--domain", b->domain_id)->check(CLI::Range(0, 232));
    cmd->add_option("--transports", b->transports)->check(CLI::IsMember({"udp", "shm"}));
    cmd->add_option("--count", b->count);
    cmd->add_option("--components", b->components);
    cmd->add_option("--rate-hz", b->rate_hz);
    cmd->add_option("--link-budget-bytes", b->link_budget_bytes);
    cmd->add_option("--link-budget-period-ms", b->link_budget_period_ms);
    cmd->add_option("--link-mtu-bytes", b->link_mtu_bytes);
    cmd->add_option("--window-ms", b->window_ms);
    cmd->add_flag("--pace", b->pace);
    cmd->add_option("--fc-factor", b->fc_factor)->check(CLI::Range(1.0, 4.0));
    cmd->add_option("--pace-jitter-ms", b->pace_jitter_ms)->check(CLI::Range(0.0, 500.0));
    cmd->add_flag("--shape", b->shape);
    cmd->add_option("--shape-mtu", b->shape_mtu)->check(CLI::Range(576, 9000));
    cmd->add_option("--work-dir", b->work_dir);
    cmd->add_option("--output", b->output, "results file (JSON)")->required();
  }

  speleo::probe::PublishOdometryOptions po;
  CLI::App* odo = app.add_subcommand("publish-odometry", "publish odometry, then fall silent");
  add_common(*odo, po.common);
  odo->add_option("--rate-hz", po.rate_hz)->check(CLI::PositiveNumber);
  odo->add_option("--active-s", po.active_s);
  odo->add_option("--silent-s", po.silent_s);
  odo->add_option("--wait-readers", po.wait_readers);
  odo->add_option("--wait-s", po.wait_s);

  speleo::probe::WatchOdometryOptions wo;
  CLI::App* watch = app.add_subcommand("watch-odometry", "count odometry deadline misses");
  add_common(*watch, wo.common);
  watch->add_option("--expect-misses", wo.expect_misses);
  watch->add_option("--timeout-s", wo.timeout_s);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*pub) return speleo::probe::publish_keyframes(pk);
    if (*sub) return speleo::probe::receive_keyframes(rk);
    if (*odo) return speleo::probe::publish_odometry(po);
    if (*watch) return speleo::probe::watch_odometry(wo);
    if (*blat) return speleo::probe::bench_latency(bl);
    if (*bthr) return speleo::probe::bench_throughput(bt);
  } catch (const std::exception& e) {
    std::cerr << "speleo-dds-probe: " << e.what() << '\n';
    return 2;
  }
  return 2;
}
