#pragma once
/// @file commands.hpp
/// @brief The speleo-sim subcommands; each adds itself to the app and runs from its callback.

#include <CLI/CLI.hpp>

namespace speleo::sim::cli {

void add_render_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_map_command(CLI::App& app);
void add_fly_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_truth_command(CLI::App& app);

}  // namespace speleo::sim::cli
