// `softshape view LOG|EXPERIMENT_DIR [--out page.html]`: the interactive viewer of a run log or of
// an experiment folder, one self-contained HTML page (viewer::writeRunPage/writeExperimentPage,
// docs/visualisation.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "softshape/viewer/viewer.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct ViewArgs {
  std::string input;
  std::string out;
  std::string robot;
  double rate{30.0};
  int points{8};
  bool force{false};
};

int fail(const std::string& message, int status = kExitUsage) {
  std::fprintf(stderr, "softshape view: %s\n", message.c_str());
  return status;
}

int runView(const ViewArgs& a) {
  if (Status s = viewer::checkAvailable(); !s) return fail(s.message());
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool folder = fs::is_directory(a.input, ec);
  const std::string out = !a.out.empty() ? a.out
                                         : (folder ? (fs::path(a.input) / "viewer.html").string()
                                                   : viewer::defaultRunPagePath(a.input));
  if (Status s = checkOutputFile("--out", out, a.force); !s) return fail(s.message());
  viewer::PageOptions options;
  options.display_rate_hz = a.rate;
  options.points_per_segment = a.points;
  options.robot = a.robot;
  auto page = folder ? viewer::writeExperimentPage(a.input, out, options)
                     : viewer::writeRunPage(a.input, out, options);
  if (!page) return fail(page.error().message);
  std::printf("softshape view: %s -> %s (%d case%s, %d frames, %.1f kB); open it in a browser\n",
              a.input.c_str(),
              page->path.c_str(),
              page->cases,
              page->cases == 1 ? "" : "s",
              page->frames,
              static_cast<double>(page->bytes) / 1e3);
  return kExitOk;
}

void addViewCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand(
      "view", "Write the interactive 3-D viewer (one HTML page) of a run log or experiment folder");
  cmd->add_option("input",
                  args->input,
                  "run log (CSV with its .json sidecar) or experiment folder (summary.json, logs/)")
      ->required();
  cmd->add_option(
      "--out", args->out, "the page (default: <log>.html beside the log, <folder>/viewer.html)");
  cmd->add_option("--robot",
                  args->robot,
                  "built-in robot or robot YAML file (default: the log sidecar's robot)");
  cmd->add_option("--rate", args->rate, "display frames per second of run time [Hz]")
      ->capture_default_str()
      ->check(numberIn(viewer::kMinDisplayRate, viewer::kMaxDisplayRate, "Hz"));
  cmd->add_option("--points", args->points, "backbone samples per segment")
      ->capture_default_str()
      ->check(integerIn(viewer::kMinPointsPerSegment, viewer::kMaxPointsPerSegment));
  cmd->add_flag("--force", args->force, "replace an existing page");
  cmd->callback([args, &exit_code]() { exit_code = runView(*args); });
}

const SubcommandRegistrar kRegistrar{88, addViewCommand};

}  // namespace
}  // namespace softshape::cli
