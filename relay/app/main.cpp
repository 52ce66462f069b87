/// @file main.cpp
/// @brief speleo-relay: the relay chain and the Earth station, on either clock.
///
///   speleo-relay des   MISSION.yaml --output DIR [--products FILE.csv] [--end-s S]
///   speleo-relay run   MISSION.yaml --output DIR [--earth] [--epoch-ns N] [--domain D] [--transport udp|shm]
///                                   [--end-s S]
///   speleo-relay earth MISSION.yaml --output DIR [same DDS options]        (= run --earth)
///   speleo-relay offer MISSION.yaml [same DDS options]   (publishes relay.load as MapProducts, on time)
///   DDS Security: the mission file's `dds: {security: {enabled: true, folder: PKI, identity: NAME}}`
///   (identity: relay for run, earth for earth / run --earth, mothership for offer).
///   DDS options on a multi-host mission: [--interface IP]... [--peer IP]... [--discovery-server ADDR:PORT
///   [--discovery-server-id N]] (without them: loopback, as qos::TransportOptions' defaults)
///
/// FILE.csv (sizes only): `offered_s,class,robot_id,bytes[,deadline_s]` per line, '#' comments.

#include <CLI/CLI.hpp>

#include <csignal>
#include <fstream>
#include <iostream>
#include <sstream>

#include "speleo/io/read_error.hpp"
#include "speleo/relay/discrete_event.hpp"
#include "speleo/relay/earth_archive.hpp"
#include "speleo/relay/realtime.hpp"
#include "speleo/relay/relay_outputs.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

std::vector<speleo::relay::Product> read_products(const std::filesystem::path& file,
                                                  const speleo::relay::RelayConfig& config) {
  using namespace speleo::relay;
  std::ifstream in(file);
  if (!in) throw speleo::io::ReadError(file, "cannot open");
  std::vector<Product> out;
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string f[5];
    int k = 0;
    while (k < 5 && std::getline(ss, f[k], ',')) ++k;
    const auto where = "line " + std::to_string(no) + ": ";
    if (k < 4)
      throw speleo::io::ReadError(file, where + "expected offered_s,class,robot_id,bytes[,deadline_s]");
    Product p;
    try {
      p.offered_s = std::stod(f[0]);
      p.robot_id = static_cast<std::uint32_t>(std::stoul(f[2]));
      p.bytes = std::stoull(f[3]);
      if (k == 5 && !f[4].empty()) p.deadline_s = std::stod(f[4]);
    } catch (const std::exception&) {
      throw speleo::io::ReadError(file, where + "not a number");
    }
    const auto c = parse_data_class(f[1]);
    if (!c) throw speleo::io::ReadError(file, where + "unknown data class '" + f[1] + "'");
    if (p.bytes == 0) throw speleo::io::ReadError(file, where + "bytes must be positive");
    if (!out.empty() && p.offered_s < out.back().offered_s)
      throw speleo::io::ReadError(file, where + "offered_s must not decrease");
    p.data_class = *c;
    if (k < 5 || f[4].empty()) {
      const double rel = config.of(*c).deadline_s;
      p.deadline_s = rel > 0 ? p.offered_s + rel : kNoDeadline;
    } else if (!(p.deadline_s > p.offered_s)) {
      throw speleo::io::ReadError(file, where + "deadline_s: a deadline in the past");
    }
    p.source_id = 1;
    p.product_id = out.size();
    out.push_back(p);
  }
  return out;
}

int run_des(const speleo::relay::RelayConfig& config, const std::filesystem::path& output,
            const std::string& products_file, double end_s) {
  using namespace speleo::relay;
  const auto products =
      products_file.empty() ? scripted_products(config, true) : read_products(products_file, config);
  RelayChain chain(config, true);
  EarthArchive archive(config.baseline_resolution);
  chain.set_deliver_hook([&](const Packet& p, double t) { archive.add(p, t); });
  const double end = run_discrete_event(chain, products, end_s);
  write_relay_outputs(chain, output / "relay", "discrete_event", end);
  archive.write(output / "earth", end);
  double last = 0.0;
  for (const auto& d : chain.deliveries()) last = std::max(last, d.t_s);
  std::cout << "{\"bytes_offered\": " << chain.bytes_offered()
            << ", \"bytes_delivered\": " << chain.bytes_delivered() << ", \"last_delivery_s\": " << last
            << ", \"end_s\": " << end << "}\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "speleo-relay: the surface -> orbiter -> Earth relay (link model, EDF scheduler, Earth station)"};
  app.require_subcommand(1);
  std::string mission, output, products, transport = "udp";
  double end_s = 0.0;
  std::uint64_t epoch_ns = 0;
  std::uint32_t domain = 0, server_id = 0;
  std::vector<std::string> interfaces, peers;
  int peers_range = 0;   // 0: the transport default
  double lease_s = 0.0;  // 0: the participant default
  std::string discovery_server;
  bool earth = false;
  auto* des = app.add_subcommand("des", "discrete-event run (fast clock)");
  auto* run = app.add_subcommand("run", "real-time relay over DDS");
  auto* earth_cmd = app.add_subcommand("earth", "real-time Earth station over DDS");
  auto* offer =
      app.add_subcommand("offer", "publish the mission's relay.load as MapProducts (stand-in mothership)");
  for (auto* c : {des, run, earth_cmd, offer}) {
    c->add_option("mission", mission, "mission YAML (its relay: section)")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--end-s", end_s, "stop at this mission time (s)");
  }
  for (auto* c : {des, run, earth_cmd}) c->add_option("--output", output, "output folder")->required();
  des->add_option("--products", products, "offered products, sizes only (CSV)")->check(CLI::ExistingFile);
  run->add_flag("--earth", earth, "be the Earth station");
  for (auto* c : {run, earth_cmd, offer}) {
    c->add_option("--epoch-ns", epoch_ns, "system-clock ns of mission second 0 (default: now)");
    c->add_option("--domain", domain, "DDS domain id");
    c->add_option("--transport", transport, "udp | shm");
    c->add_option("--interface", interfaces, "IPv4 address this process may use (repeat; default 127.0.0.1)");
    c->add_option("--peer", peers, "initial peer for simple discovery (repeat; default 127.0.0.1)");
    c->add_option("--peers-range", peers_range, "participant ids announced to on each initial peer (1-120)")
        ->check(CLI::Range(1, 120));
    c->add_option("--lease-s", lease_s, "participant discovery lease in seconds (1-3600; default 3)")
        ->check(CLI::Range(1.0, 3600.0));
    c->add_option("--discovery-server", discovery_server, "ADDR:PORT: be a client of this discovery server");
    c->add_option("--discovery-server-id", server_id, "the server's id (fast-discovery-server -i)");
  }
  CLI11_PARSE(app, argc, argv);
  try {
    const speleo::relay::RelayConfig config = speleo::relay::load_relay_config(mission);
    if (des->parsed()) return run_des(config, output, products, end_s);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    speleo::relay::RealtimeOptions o;
    o.output = output;
    o.dds.domain_id = domain;
    o.dds.transport.kind = speleo::qos::parse_transport_kind(transport);
    if (!interfaces.empty()) o.dds.transport.interface_whitelist = interfaces;
    if (!peers.empty()) o.dds.transport.initial_peers = peers;
    if (peers_range > 0) o.dds.transport.max_initial_peers_range = static_cast<std::uint32_t>(peers_range);
    if (lease_s > 0.0) o.dds.lease_duration_s = lease_s;
    if (!discovery_server.empty())
      o.dds.discovery_server = speleo::qos::parse_discovery_server(discovery_server, server_id);
    const std::string identity = offer->parsed()                  ? "mothership"
                                 : (earth_cmd->parsed() || earth) ? "earth"
                                                                  : "relay";
    const speleo::io::SecurityFields security = speleo::relay::load_relay_security(mission, identity);
    o.dds.security = {security.enabled, security.folder, security.identity};
    o.dds.validate();
    o.clock.scale = config.time_scale;
    o.clock.epoch_ns =
        epoch_ns != 0 ? epoch_ns
                      : static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                       std::chrono::system_clock::now().time_since_epoch())
                                                       .count());
    o.end_s = end_s > 0.0 ? end_s : config.end_s;
    o.stop = &g_stop;
    if (offer->parsed()) return speleo::relay::run_offer_realtime(config, o);
    if (earth_cmd->parsed() || earth) return speleo::relay::run_earth_realtime(config, o);
    return speleo::relay::run_relay_realtime(config, o);
  } catch (const std::exception& e) {
    std::cerr << "speleo-relay: " << e.what() << "\n";
    return 2;
  }
}
