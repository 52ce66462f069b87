/// @file main.cpp
/// @brief speleo-robot: parses the command line, builds the robot agent, runs it, stops it on SIGINT/SIGTERM.

#include <signal.h>

#include <atomic>
#include <ctime>
#include <exception>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "speleo/robot_agent/robot_app.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"speleo-robot: one robot agent (GMM keyframes over DDS, peers' keyframes into a local grid)"};
  std::string config;
  std::string output;
  bool exit_when_settled = false;
  bool check_only = false;
  cli.add_option("--config", config, "Robot config YAML (see speleo/robot_agent/robot_options.hpp)")
      ->required();
  cli.add_option("--output", output, "Output folder (stats.json, grid.bin, ...)")->required();
  cli.add_flag("--exit-when-settled", exit_when_settled,
               "Return once the input is done and every peer's keyframes were applied");
  cli.add_flag("--check", check_only, "Validate the config and exit");
  CLI11_PARSE(cli, argc, argv);

  // Block the stop signals in every thread (DDS's included); one thread waits for them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  try {
    speleo::robot_agent::RobotOptions options = speleo::robot_agent::load_robot_options(config);
    options.output_dir = output;
    if (check_only) {
      std::cout << config << ": ok (robot " << options.robot_id << ", " << options.peers.size()
                << " peers)\n";
      return 0;
    }
    speleo::robot_agent::RobotApp app(std::move(options));
    std::atomic<bool> done{false};
    std::thread signals([&] {
      const timespec poll{0, 200'000'000};
      while (!done) {
        if (sigtimedwait(&stop_signals, nullptr, &poll) > 0) {
          app.request_stop();
          return;
        }
      }
    });
    const int code = app.run(exit_when_settled);
    done = true;
    signals.join();
    return code;
  } catch (const std::exception& e) {
    std::cerr << "speleo-robot: " << e.what() << std::endl;
    return 2;
  }
}
