// speleo-sim: cave worlds, a depth camera, flights and benchmarks (see commands.hpp).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"speleo-sim: cave worlds, a simulated depth camera, flights, ground truth, benchmarks"};
  app.require_subcommand(1);
  speleo::sim::cli::add_render_command(app);
  speleo::sim::cli::add_info_command(app);
  speleo::sim::cli::add_map_command(app);
  speleo::sim::cli::add_fly_command(app);
  speleo::sim::cli::add_bench_command(app);
  speleo::sim::cli::add_truth_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "speleo-sim: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
