// The data subcommands of `fusion` (scan, prep, run, eval); each lives in its own *_command.cpp.
#include "commands.hpp"

namespace fusion::cli {

void add_scan_command(CLI::App& app);  // scan_command.cpp
void add_prep_command(CLI::App& app);  // prep_command.cpp
void add_run_command(CLI::App& app);   // run_command.cpp
void add_eval_command(CLI::App& app);  // eval_command.cpp

void add_data_commands(CLI::App& app) {
  add_scan_command(app);
  add_prep_command(app);
  add_run_command(app);
  add_eval_command(app);
}

}  // namespace fusion::cli
