// The subcommands of the `fusion` tool; each file adds one to the app and runs it from its callback.
// Which exist is decided at build time (cmake/FusionCliSources.cmake): the data commands with the
// data library (FUSION_CLI_DATA_COMMANDS), the simulator with its library (FUSION_CLI_SIM_COMMANDS).
#pragma once

#include <CLI/CLI.hpp>

namespace fusion::cli {

// How the commands run. parse_only: the command-line fuzz target (fuzz/fuzz_cli.cpp); the commands
// that write files (sim, prep, run, random-weights) stop after parsing and validating their arguments.
struct CliContext {
  bool parse_only = false;
};

void add_commands(CLI::App& app, const CliContext& context = {});  // all that were built (app.cpp)

void add_info_command(CLI::App& app);                                    // fusion info WEIGHTS [--json]
void add_golden_command(CLI::App& app);                                  // fusion golden WEIGHTS GOLDEN [--json]
void add_random_weights_command(CLI::App& app, const CliContext& context);  // fusion random-weights OUT --kind K

#if FUSION_CLI_DATA_COMMANDS
void add_scan_command(CLI::App& app);                        // scan_command.cpp
void add_prep_command(CLI::App& app, const CliContext& context);  // prep_command.cpp
void add_run_command(CLI::App& app, const CliContext& context);   // run_command.cpp
void add_eval_command(CLI::App& app);                        // eval_command.cpp
#endif
#if FUSION_CLI_SIM_COMMANDS
void add_sim_command(CLI::App& app, const CliContext& context);   // sim_command.cpp
#endif

}  // namespace fusion::cli
