// libFuzzer target: the `fusion` command line. The input is split at NUL bytes into at most 24
// arguments and parsed by the real app (tools/fusion/app.cpp: every subcommand, option and
// validator). The commands that only read files (info, golden, eval, scan) run for real, so a
// hostile path or value must end in an exception with a message (what main() prints), never a
// crash; the commands that write (sim, prep, run, random-weights) are parsed and validated only,
// so the fuzzer does not fill the disk.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.hpp"

// What the live commands print goes nowhere (libFuzzer reports on stderr).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (std::freopen("/dev/null", "w", stdout) == nullptr) return 1;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args{"fusion"};
  std::string cur;
  for (std::size_t i = 0; i < size && args.size() < 24; ++i) {
    if (data[i] == 0) {
      args.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(char(data[i]));
    }
  }
  if (args.size() < 24) args.push_back(cur);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());

  CLI::App app{"fusion-v1 odometry engine"};
  fusion::cli::add_commands(app, fusion::cli::CliContext{true});
  try {
    app.parse(int(argv.size()), argv.data());
  } catch (const CLI::ParseError&) {
    // a usage error: main() prints it and exits non-zero
  } catch (const std::exception&) {
    // a named failure: main() prints "fusion: error: ..." and exits 1
  }
  return 0;
}
