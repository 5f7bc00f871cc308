// softshape: one binary, subcommands (docs/architecture.md). Thin: parse, call the library, print.
// Exit codes: 0 ok, 1 the run failed, 2 bad usage or input (one line "softshape[ <cmd>]: <what>").
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/suggest.hpp"
#include "softshape/core/version.hpp"

#include "commands.hpp"

namespace softshape::cli {
std::vector<SubcommandEntry>& subcommandRegistry() {
  static std::vector<SubcommandEntry> registry;
  return registry;
}
}  // namespace softshape::cli

namespace {

constexpr int kUsageError = 2;

int usageError(const std::string& who, const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", who.c_str(), what.c_str());
  return kUsageError;
}

std::string didYouMean(std::string_view word, const std::vector<std::string>& candidates) {
  const auto best = softshape::closestMatch(word, candidates);
  return best ? ": did you mean '" + *best + "'?" : std::string();
}

std::vector<std::string> subcommandNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const auto* sub : app.get_subcommands({})) names.push_back(sub->get_name());
  return names;
}

/// Every spelling of every option of `app` ("--duration", "-j", "--help").
std::vector<std::string> optionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const auto* opt : app.get_options()) {
    for (const auto& l : opt->get_lnames()) names.push_back("--" + l);
    for (const auto& s : opt->get_snames()) names.push_back("-" + s);
  }
  return names;
}

/// "unknown option '--durration': did you mean '--duration'?" or "unexpected argument 'foo'" for
/// the first argument `app` did not take.
std::string describeExtras(const CLI::App& app, const std::vector<std::string>& extras) {
  if (extras.empty()) return "unexpected arguments";
  const std::string& first = extras.front();
  if (first.size() > 1 && first[0] == '-') {
    const std::string name = first.substr(0, first.find('='));
    return "unknown option '" + name + "'" + didYouMean(name, optionNames(app));
  }
  return "unexpected argument '" + first + "'";
}

/// "Could not convert: --jobs = abc" → "option --jobs: value 'abc': expected an integer".
std::string describeConversion(const CLI::App& app, const std::string& what) {
  const std::string prefix = "Could not convert: ";
  const auto eq = what.find(" = ");
  if (what.rfind(prefix, 0) != 0 || eq == std::string::npos) return what;
  const std::string name = what.substr(prefix.size(), eq - prefix.size());
  const std::string value = what.substr(eq + 3);
  std::string expected = "a value of the option's type";
  if (const CLI::Option* opt = app.get_option_no_throw(name)) {
    const std::string type = opt->get_type_name();
    if (type.rfind("UINT", 0) == 0)
      expected = "a non-negative integer";
    else if (type.rfind("INT", 0) == 0)
      expected = "an integer";
    else if (type.rfind("FLOAT", 0) == 0)
      expected = "a number";
  }
  return "option " + name + ": value '" + value + "': expected " + expected;
}

/// One line for a parse error of `app` (the top-level app or the subcommand being parsed).
std::string describe(const CLI::App& app, const CLI::ParseError& e) {
  const std::string what = e.what();
  if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr)
    return describeExtras(app, app.remaining());
  if (dynamic_cast<const CLI::ConversionError*>(&e) != nullptr)
    return describeConversion(app, what);
  // "--jobs: 1 required INT missing" (the flag last, no value after it).
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr && what.ends_with(" missing") &&
      what.find(": ") != std::string::npos)
    return "option " + what.substr(0, what.find(": ")) + ": expected a value after the flag";
  // ValidationError, ArgumentMismatch, RequiredError, ...: "--jobs: <what>" → "option --jobs: ...".
  if (what.rfind("--", 0) == 0 || (what.size() > 1 && what[0] == '-' && what[1] != ' '))
    return "option " + what;
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "softshape: model-based shape regulation of soft robots\n"
      "exit codes: 0 ok, 1 the run failed, 2 bad usage or input"};
  app.require_subcommand(1);
  app.set_version_flag("--version",
                       std::string("softshape ") + std::string(softshape::version()) + " (git " +
                           std::string(softshape::gitHash()) + "; dynamics kernels: " +
                           std::string(softshape::kernelInstructionSet()) + ")",
                       "print the version and the git commit and exit");
  int exit_code = 0;
  auto& registry = softshape::cli::subcommandRegistry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) {
    return a.order < b.order;
  });
  for (const auto& entry : registry) entry.factory(app, exit_code);

  // The first argument names the subcommand (the top level has only --help and --version).
  const std::vector<std::string> commands = subcommandNames(app);
  if (argc < 2)
    return usageError("softshape",
                      "a subcommand is required: expected one of " +
                          CLI::detail::join(commands, ", ") + " (--help)");
  const std::string first = argv[1];
  if (first.empty() || first[0] != '-') {
    if (std::find(commands.begin(), commands.end(), first) == commands.end()) {
      std::string hint = didYouMean(first, commands);
      if (hint.empty()) hint = ": expected one of " + CLI::detail::join(commands, ", ");
      return usageError("softshape", "unknown subcommand '" + first + "'" + hint);
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version: printed on stdout, exit 0
  } catch (const CLI::ParseError& e) {
    const auto parsed = app.get_subcommands();
    if (parsed.empty()) {
      const auto extras = app.remaining();
      return usageError("softshape",
                        extras.empty() ? describe(app, e) : describeExtras(app, extras));
    }
    const CLI::App& sub = *parsed.front();
    return usageError("softshape " + sub.get_name(), describe(sub, e));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "softshape: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
