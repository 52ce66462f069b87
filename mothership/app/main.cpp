/// @file main.cpp
/// @brief speleo-mothership: loads the config, runs the service; SIGINT/SIGTERM stop it (after a final
/// export), SIGUSR1 asks for an export now. --replay-export rebuilds the map from the journal and exports it
/// once, without DDS.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <exception>
#include <iostream>
#include <memory>
#include <thread>

#include <CLI/CLI.hpp>

#include "speleo/mothership/mothership_service.hpp"
#include "speleo/mothership/static_server.hpp"

int main(int argc, char** argv) {
  CLI::App cli{
      "speleo-mothership: fuses every robot's keyframe GMMs into one global map, journals and exports it"};
  std::string config;
  std::string output;
  bool check_only = false;
  cli.add_option("--config", config, "Mothership config YAML (see speleo/mothership/mothership_options.hpp)");
  cli.add_option("--output", output, "Export folder (overrides the config's output_dir)");
  cli.add_flag("--check", check_only, "Validate the config and exit");
  bool replay_export = false;
  cli.add_flag("--replay-export", replay_export,
               "Replay the output folder's journal, write one export from it and exit (no DDS)");
  // The dashboard (mothership/dashboard/README.md): with --config while the service runs, without it alone.
  int serve_port = -1;
  speleo::mothership::StaticServerOptions web;
  web.dashboard_dir = SPELEO_DASHBOARD_DIST;
  cli.add_option("--serve", serve_port, "Serve the dashboard on this port (0: a free one)")
      ->check(CLI::Range(0, 65535));
  cli.add_option("--export", web.export_dir,
                 "Folder served at /export/: a mission's output (default: the output folder's parent)");
  cli.add_option("--dashboard", web.dashboard_dir, "Built dashboard page")->capture_default_str();
  cli.add_option("--bind", web.bind_address, "Address the dashboard listens on")->capture_default_str();
  CLI11_PARSE(cli, argc, argv);
  if (config.empty() && serve_port < 0) {
    std::cerr
        << "speleo-mothership: --config is required (or --serve PORT --export DIR to serve the dashboard)\n";
    return 2;
  }

  // Block the signals in every thread (DDS's included); one thread waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  try {
    std::unique_ptr<speleo::mothership::StaticServer> server;
    web.port = static_cast<std::uint16_t>(std::max(serve_port, 0));
    if (config.empty()) {  // only the dashboard, until SIGINT or SIGTERM
      server = speleo::mothership::start_dashboard_server(web, std::cout);
      for (int sig = 0; sig != SIGINT && sig != SIGTERM;) sigwait(&signals, &sig);
      return 0;
    }
    speleo::mothership::MothershipOptions options = speleo::mothership::load_mothership_options(config);
    if (!output.empty()) options.output_dir = output;
    if (check_only) {
      std::cout << config << ": ok (" << options.robots.size() << " robots, output "
                << options.output_dir.string() << ")\n";
      return 0;
    }
    if (replay_export) {
      const speleo::mothership::CoreSnapshot snap = speleo::mothership::export_from_journal(
          options, static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                  std::chrono::system_clock::now().time_since_epoch())
                                                  .count()));
      std::cout << (options.output_dir / "journal.sgj").string() << ": " << snap.replay.records
                << " keyframes replayed, exported into " << options.output_dir.string() << "\n";
      if (!snap.replay.tail_problem.empty())
        std::cerr << "speleo-mothership: " << snap.replay.tail_problem << "\n";
      return 0;
    }
    if (serve_port >= 0 && web.export_dir.empty())
      web.export_dir = std::filesystem::absolute(options.output_dir).parent_path();
    if (serve_port >= 0) server = speleo::mothership::start_dashboard_server(web, std::cout);
    speleo::mothership::MothershipService service(options);
    std::atomic<bool> done{false};
    std::thread waiter([&] {
      const timespec poll{0, 200'000'000};
      while (!done) {
        const int sig = sigtimedwait(&signals, nullptr, &poll);
        if (sig == SIGUSR1) {
          service.request_export();
        } else if (sig == SIGINT || sig == SIGTERM) {
          service.request_stop();
          return;
        }
      }
    });
    std::cerr << "speleo-mothership: running, exports in " << options.output_dir.string() << std::endl;
    const int code = service.run();
    done = true;
    waiter.join();
    return code;
  } catch (const std::exception& e) {
    std::cerr << "speleo-mothership: " << e.what() << std::endl;
    return 2;
  }
}
