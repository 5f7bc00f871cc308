// softshape export LOG|DIR --mat out.mat: a run log (runlog::writeMatFile) or an experiment folder
// (runlog::writeMatResults) as a MATLAB/Octave struct.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "softshape/core/read_file.hpp"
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

/// An experiment folder (<out>/<robot>/<id>/: summary.json, logs/*.csv) as one struct.
int exportResults(const ExportArgs& a) {
  namespace fs = std::filesystem;
  const fs::path dir(a.log);
  const fs::path summary_path = dir / "summary.json";
  auto text = readFileBounded(summary_path.string(), std::uint64_t{1} << 26, "experiment summary");
  if (!text) {
    std::fprintf(stderr,
                 "softshape export: %s: not a run log and not an experiment folder (%s)\n",
                 a.log.c_str(),
                 text.error().message.c_str());
    return kExitUsage;
  }
  nlohmann::json summary = nlohmann::json::parse(*text, nullptr, false);
  if (summary.is_discarded()) {
    std::fprintf(stderr, "softshape export: %s: not valid JSON\n", summary_path.c_str());
    return kExitUsage;
  }
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / "logs", ec)) {
    if (entry.path().extension() == ".csv") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<runlog::LogFile> logs;
  for (const auto& f : files) {
    auto log = runlog::readLog(f);
    if (!log) {
      std::fprintf(stderr, "softshape export: %s\n", log.error().message.c_str());
      return kExitUsage;
    }
    logs.push_back(std::move(*log));
  }
  const std::string variable = a.variable == "log" ? "results" : a.variable;
  if (Status s = runlog::writeMatResults(summary, logs, a.mat, variable); !s) {
    std::fprintf(stderr, "softshape export: %s\n", s.message().c_str());
    return kExitWriteFailed;
  }
  std::printf("softshape export: %s (summary, %zu logs) -> %s, struct '%s'\n",
              a.log.c_str(),
              logs.size(),
              a.mat.c_str(),
              variable.c_str());
  return kExitOk;
}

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
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(a.log, ec)) return exportResults(a);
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
  auto* cmd = app.add_subcommand(
      "export", "Write a run log or an experiment's results as a MATLAB/Octave .mat struct");
  cmd->add_option("log",
                  args->log,
                  "run log (CSV with its .json sidecar) or experiment folder (summary.json, logs/)")
      ->required();
  cmd->add_option("--mat", args->mat, "output .mat file (MAT 5, zlib)")->required();
  cmd->add_option("--name", args->variable, "name of the struct in the file")
      ->capture_default_str();
  cmd->add_flag("--force", args->force, "replace an existing --mat file");
  cmd->callback([args, &exit_code]() { exit_code = runExport(*args); });
}

const SubcommandRegistrar kRegistrar{85, addExportCommand};

}  // namespace
}  // namespace softshape::cli
