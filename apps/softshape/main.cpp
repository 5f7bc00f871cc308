// softshape: one binary, subcommands (docs/architecture.md). Thin: parse, call the library, print.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>

#include "commands.hpp"

namespace softshape::cli {
std::vector<SubcommandEntry>& subcommandRegistry() {
  static std::vector<SubcommandEntry> registry;
  return registry;
}
}  // namespace softshape::cli

int main(int argc, char** argv) {
  CLI::App app{"softshape: model-based shape regulation of soft robots"};
  app.require_subcommand(1);
  int exit_code = 0;
  auto& registry = softshape::cli::subcommandRegistry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) {
    return a.order < b.order;
  });
  for (const auto& entry : registry) entry.factory(app, exit_code);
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
