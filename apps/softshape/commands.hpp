#pragma once
// Subcommand registry: each cmd_*.cpp registers its subcommand with a static SubcommandRegistrar,
// so adding a command is adding a file (the folder is globbed).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace softshape::cli {

/// Exit statuses of every command (docs/cli.md "Exit status").
enum ExitStatus : int {
  kExitOk = 0,           ///< done, every case or run completed
  kExitFailed = 1,       ///< ran, but a case or run failed (diverged, device fault, …)
  kExitUsage = 2,        ///< bad input: a flag, a value or a file; nothing was run
  kExitInterrupted = 3,  ///< stopped by SIGINT/SIGTERM; what completed is recorded as such
  kExitWriteFailed = 4,  ///< an output could not be written (the record is incomplete)
};

/// Adds one subcommand to `app`; its callback sets `exit_code` (an ExitStatus).
using SubcommandFactory = std::function<void(CLI::App& app, int& exit_code)>;

struct SubcommandEntry {
  int order;  ///< position in --help (model 10, simulate 20, experiment 30, tune 40, identify 50,
              ///< run 60, emulate 70, track 80, plot 90)
  SubcommandFactory factory;
};

std::vector<SubcommandEntry>& subcommandRegistry();

/// `static const SubcommandRegistrar registrar{order, addXCommand};` in a command's .cpp file.
struct SubcommandRegistrar {
  SubcommandRegistrar(int order, SubcommandFactory factory) {
    subcommandRegistry().push_back({order, std::move(factory)});
  }
};

}  // namespace softshape::cli
