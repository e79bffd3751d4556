// The `fusion` app: every subcommand registered on one CLI::App (shared by main.cpp and the
// command-line fuzz target, fuzz/fuzz_cli.cpp, so both parse exactly the same arguments).
#include "commands.hpp"

namespace fusion::cli {

void add_commands(CLI::App& app) {
  app.require_subcommand(1);
  add_info_command(app);
  add_golden_command(app);
  add_random_weights_command(app);
  if (&add_data_commands != nullptr) add_data_commands(app);
  if (&add_sim_commands != nullptr) add_sim_commands(app);
}

}  // namespace fusion::cli
