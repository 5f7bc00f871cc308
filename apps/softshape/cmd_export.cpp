// softshape export LOG --mat out.mat: a run log as a MATLAB/Octave struct (runlog::writeMatFile).
#include <cstdio>
#include <memory>
#include <string>

#include "softshape/runlog/log.hpp"
#include "softshape/runlog/mat_export.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct ExportArgs {
  std::string log;
  std::string mat;
  std::string variable{"log"};
  bool force{false};
};

int runExport(const ExportArgs& a) {
  const auto fail = [](const std::string& message) {
    std::fprintf(stderr, "softshape export: %s\n", message.c_str());
    return static_cast<int>(kExitUsage);
  };
  if (!runlog::matExportAvailable())
    return fail(
        "option --mat: this softshape was built without libmatio (install libmatio-dev, "
        "scripts/setup.sh does, and rebuild)");
  if (Status s = checkOutputFile("--mat", a.mat, a.force); !s) return fail(s.message());
  auto log = runlog::readLog(a.log);
  if (!log) return fail(log.error().message);
  if (Status s = runlog::writeMatFile(*log, a.mat, a.variable); !s) {
    std::fprintf(stderr, "softshape export: %s\n", s.message().c_str());
    return kExitWriteFailed;
  }
  std::printf("softshape export: %s (%d rows, %d columns) -> %s, struct '%s'\n",
              a.log.c_str(),
              log->table.rows,
              log->table.numColumns(),
              a.mat.c_str(),
              a.variable.c_str());
  return kExitOk;
}

void addExportCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand("export", "Write a run log as a MATLAB/Octave .mat struct");
  cmd->add_option("log", args->log, "run log (CSV with its .json sidecar)")->required();
  cmd->add_option("--mat", args->mat, "output .mat file (MAT 5, zlib)")->required();
  cmd->add_option("--name", args->variable, "name of the struct in the file")
      ->capture_default_str();
  cmd->add_flag("--force", args->force, "replace an existing --mat file");
  cmd->callback([args, &exit_code]() { exit_code = runExport(*args); });
}

const SubcommandRegistrar kRegistrar{85, addExportCommand};

}  // namespace
}  // namespace softshape::cli
