// `fusion`: the command-line front end of the engine. Every failure is reported as one line
// "fusion: error: ..." and a non-zero exit status.
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"fusion-v1 odometry engine"};
  fusion::cli::add_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fusion: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
