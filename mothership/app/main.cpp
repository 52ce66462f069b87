/// @file main.cpp
/// @brief speleo-mothership: loads the config, runs the service; SIGINT/SIGTERM stop it (after a final
/// export), SIGUSR1 asks for an export now.

#include <signal.h>

#include <atomic>
#include <ctime>
#include <exception>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "speleo/mothership/mothership_service.hpp"

int main(int argc, char** argv) {
  CLI::App cli{
      "speleo-mothership: fuses every robot's keyframe GMMs into one global map, journals and exports it"};
  std::string config;
  std::string output;
  bool check_only = false;
  cli.add_option("--config", config, "Mothership config YAML (see speleo/mothership/mothership_options.hpp)")
      ->required();
  cli.add_option("--output", output, "Export folder (overrides the config's output_dir)");
  cli.add_flag("--check", check_only, "Validate the config and exit");
  CLI11_PARSE(cli, argc, argv);

  // Block the signals in every thread (DDS's included); one thread waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  try {
    speleo::mothership::MothershipOptions options = speleo::mothership::load_mothership_options(config);
    if (!output.empty()) options.output_dir = output;
    if (check_only) {
      std::cout << config << ": ok (" << options.robots.size() << " robots, output "
                << options.output_dir.string() << ")\n";
      return 0;
    }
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
