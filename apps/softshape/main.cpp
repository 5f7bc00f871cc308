// softshape: one binary, subcommands (DESIGN.md §5). Thin: parse, call the library, print.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"softshape: model-based shape regulation of soft robots"};
  app.require_subcommand(1);
  int exit_code = 0;
  softshape::cli::addModelCommand(app, exit_code);
  softshape::cli::addSimulateCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "softshape: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
