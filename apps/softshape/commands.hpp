#pragma once
#include <CLI/CLI.hpp>

namespace softshape::cli {
/// Each subcommand registers itself; `exit_code` is set by its callback on failure.
void addModelCommand(CLI::App& app, int& exit_code);
void addSimulateCommand(CLI::App& app, int& exit_code);
}  // namespace softshape::cli
