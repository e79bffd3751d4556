// The subcommands of the `fusion` tool; each file adds one to the app and runs it from its callback.
#pragma once

#include <CLI/CLI.hpp>

namespace fusion::cli {

void add_commands(CLI::App& app);  // all of the below (app.cpp)

// True in the command-line fuzz target: the commands that write files (sim, prep, run,
// random-weights) stop after parsing and validating their arguments.
inline bool& parse_only() {
  static bool value = false;
  return value;
}

void add_info_command(CLI::App& app);            // fusion info WEIGHTS [--json]
void add_golden_command(CLI::App& app);          // fusion golden WEIGHTS GOLDEN [--json]
void add_random_weights_command(CLI::App& app);  // fusion random-weights OUT --kind K

// Subcommands over sensor data, defined in the files listed by fusion/data_commands.cmake; each
// is declared weak so the tool links before they exist.
[[gnu::weak]] void add_data_commands(CLI::App& app);  // scan, prep (KITTI readers, pre-processing)
[[gnu::weak]] void add_sim_commands(CLI::App& app);   // sim (synthetic KITTI-format sequences)

}  // namespace fusion::cli
