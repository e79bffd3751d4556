// The `fusion` app: every subcommand that was built, registered on one CLI::App (shared by main.cpp
// and the command-line fuzz target, fuzz/fuzz_cli.cpp, so both parse exactly the same arguments).
#include "commands.hpp"

namespace fusion::cli {

void add_commands(CLI::App& app, const CliContext& context) {
  app.require_subcommand(1);
  add_info_command(app);
  add_golden_command(app);
  add_random_weights_command(app, context);
#if FUSION_CLI_DATA_COMMANDS
  add_scan_command(app);
  add_prep_command(app, context);
  add_run_command(app, context);
  add_eval_command(app);
#endif
#if FUSION_CLI_SIM_COMMANDS
  add_sim_command(app, context);
#endif
}

}  // namespace fusion::cli
