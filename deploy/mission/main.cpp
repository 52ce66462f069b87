/// @file main.cpp
/// @brief speleo-mission: `speleo-mission run MISSION.yaml --output DIR [--duration S]` (and `check`, and
/// `configs MISSION.yaml --output DIR`: the per-host files of a multi-host mission, host_configs.hpp).

#include <signal.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "speleo/mission/host_configs.hpp"
#include "speleo/mission/mission_runner.hpp"

namespace {
#ifdef SPELEO_MOTHERSHIP_EXECUTABLE
constexpr const char* kMothershipExecutable = SPELEO_MOTHERSHIP_EXECUTABLE;
#else
constexpr const char* kMothershipExecutable = "speleo-mothership";
#endif
std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"speleo-mission: runs a Speleo mission's processes on this machine"};
  cli.require_subcommand(1);
  std::string mission_file;
  speleo::mission::RunOptions run;
  std::string output;
  double duration = 0.0;
  std::uint32_t domain = 0;
  std::string transport;
  bool own_only = false;
  std::string method;
  std::string robot_bin = SPELEO_ROBOT_EXECUTABLE;

  CLI::App* run_cmd =
      cli.add_subcommand("run", "Validate MISSION.yaml, start every robot, stop them, check outputs");
  run_cmd->add_option("mission", mission_file, "Mission YAML (see deploy/missions/)")->required();
  run_cmd->add_option("--output", output, "Output folder (DIR/robots/<id>/..., DIR/mission.json)")
      ->required();
  CLI::Option* duration_opt = run_cmd->add_option("--duration", duration, "Run at most this long, s");
  CLI::Option* domain_opt = run_cmd->add_option("--domain", domain, "Override dds.domain_id");
  CLI::Option* transport_opt = run_cmd->add_option("--transport", transport, "Override dds.transport")
                                   ->check(CLI::IsMember({"udp", "shm"}));
  CLI::Option* own_opt =
      run_cmd->add_flag("--record-own-only", own_only, "Also write grid_own.bin per robot");
  CLI::Option* method_opt = run_cmd->add_option("--method", method, "Override method (gmm, og, om)")
                                ->check(CLI::IsMember({"gmm", "og", "om"}));
  run_cmd->add_option("--robot-bin", robot_bin, "speleo-robot executable")->capture_default_str();

  CLI::App* check_cmd = cli.add_subcommand("check", "Validate MISSION.yaml and exit");
  check_cmd->add_option("mission", mission_file, "Mission YAML")->required();
  CLI::App* configs_cmd = cli.add_subcommand(
      "configs", "Write each host's config files (multi-host: copy DIR/<host>/ to /etc/speleo)");
  configs_cmd->add_option("mission", mission_file, "Mission YAML")->required();
  configs_cmd->add_option("--output", output, "Output folder (DIR/robot<ID>/, DIR/mothership/, ...)")
      ->required();
  CLI11_PARSE(cli, argc, argv);

  try {
    speleo::mission::MissionOptions mission = speleo::mission::load_mission(mission_file);
    if (*method_opt) mission.method = *speleo::baselines::parse_map_method(method);
    if (*check_cmd) {
      std::cout << mission_file << ": ok (" << mission.robots.size() << " robots)\n";
      return 0;
    }
    if (*configs_cmd) {
      const auto epoch = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch() + std::chrono::minutes(10))
                             .count();
      for (const auto& p :
           speleo::mission::write_host_configs(mission, output, static_cast<std::uint64_t>(epoch)))
        std::cout << p.string() << "\n";
      return 0;
    }
    run.output_dir = output;
    if (*duration_opt) {
      if (!(duration > 0.0)) throw std::invalid_argument("--duration: must be > 0");
      run.duration_s = duration;
    }
    if (*domain_opt) {
      if (domain > 232) throw std::invalid_argument("--domain: must be in [0, 232]");
      run.domain_id = domain;
    }
    if (*transport_opt) run.transport = transport;
    if (*own_opt) run.record_own_only = own_only;
    run.robot_executable = robot_bin;
    run.mothership_executable = SPELEO_MOTHERSHIP_EXECUTABLE;
    run.relay_executable = SPELEO_RELAY_EXECUTABLE;
    run.pki_script = SPELEO_MAKE_PKI_SCRIPT;
    if (!std::filesystem::exists(run.robot_executable))
      throw std::invalid_argument("--robot-bin: " + robot_bin + " does not exist");

    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    const speleo::mission::MissionOutcome outcome = speleo::mission::run_mission(mission, run, g_stop);
    std::cout << "stopped (" << outcome.stop_reason << ") after " << outcome.wall_s << " s\n";
    for (const auto& r : outcome.robots) {
      std::cout << "  robot " << r.id << ": exit " << r.exit_code
                << (r.settled ? ", settled" : ", not settled")
                << (r.problem.empty() ? "" : ", FAILED: " + r.problem) << "\n";
    }
    std::cout << "outputs: " << (run.output_dir / "mission.json").string() << ", "
              << (run.output_dir / "robots").string()
              << "/<id>/{stats.json,grid.bin,grid_occupied.ply,map.json,"
              << "robot.yaml,robot.log}\n";
    const std::filesystem::path exported = run.output_dir / "mothership";
    if (std::filesystem::exists(exported / "summary.json")) {  // the mothership's export: how to look at it
      std::cout << "export folder: " << exported.string() << "\n"
                << "dashboard: " << kMothershipExecutable << " --serve 8080 --export "
                << run.output_dir.string() << "   then open http://127.0.0.1:8080/\n";
    }
    return outcome.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "speleo-mission: " << e.what() << std::endl;
    return 2;
  }
}
