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
  pub->add_option("--hold-s", pk.hold_s);

  speleo::probe::ReceiveKeyframesOptions rk;
  CLI::App* sub = app.add_subcommand("receive-keyframes", "receive and validate keyframes");
  add_common(*sub, rk.common);
  sub->add_option("--expect", rk.expect);
  sub->add_option("--timeout-s", rk.timeout_s);
  sub->add_option("--dump", rk.dump);
  sub->add_flag("--until-writer-lost", rk.until_writer_lost);
  sub->add_option("--lost-timeout-s", rk.lost_timeout_s);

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
  } catch (const std::exception& e) {
    std::cerr << "speleo-dds-probe: " << e.what() << '\n';
    return 2;
  }
  return 2;
}
