// `softshape experiment`: the thesis's experiments (Table III) on the simulated robot as one
// command → results tables (terminal, CSV, Markdown), logs, plots.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "softshape/experiment/report.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/rt/periodic_loop.hpp"
#ifdef SOFTSHAPE_HAVE_VIEWER
#include "softshape/viewer/viewer.hpp"
#endif

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct ExperimentArgs {
  std::string experiment{"SI"};
  std::string robot{"sv2"};
  std::string out{"experiment-results"};
  int jobs{0};  ///< 0 when --jobs is absent: all cores
  bool no_plots{false};
  bool no_logs{false};
  bool print_spec{false};
  bool force{false};
  std::string python{"/usr/bin/python3"};
  std::string path;
  std::string backend{"sim"};
  std::string rig;
  std::string plot_script;
  std::string variant;  ///< --variant: a named variant of the spec(s), empty = as written
  std::vector<std::string> given;  ///< the flags given explicitly on the command line
  [[nodiscard]] bool isGiven(const std::string& flag) const {
    return std::find(given.begin(), given.end(), flag) != given.end();
  }
};

int fail(const std::string& message, int status = kExitUsage) {
  std::fprintf(stderr, "softshape experiment: %s\n", message.c_str());
  return status;
}

const char* signalName(int signo) {
  return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "a signal";
}

/// <out>/<robot>/<experiment>[-<variant>]: variants of an experiment do not share a folder.
std::string reportFolder(const ExperimentArgs& a,
                         const Model& model,
                         const experiment::ExperimentSpec& spec) {
  return fmt::format("{}/{}/{}{}",
                     a.out,
                     model.name,
                     spec.id == "Vp" ? "vp_exponent" : experiment::slug(spec.id),
                     spec.variant.empty() ? std::string() : "-" + spec.variant);
}

/// The plot script: --plot-script, $SOFTSHAPE_PLOT_SCRIPT, or python/plot_experiment.py in the
/// current folder, the source tree above the executable, or the installed share/softshape/.
std::string findPlotScript(const ExperimentArgs& a) {
  namespace fs = std::filesystem;
  if (!a.plot_script.empty()) return a.plot_script;
  if (const char* env = std::getenv("SOFTSHAPE_PLOT_SCRIPT")) return env;
  std::error_code ec;
  const fs::path rel = fs::path("python") / "plot_experiment.py";
  if (fs::exists(fs::current_path() / rel, ec)) return (fs::current_path() / rel).string();
  // Walk up from the executable (build/<folder>/apps/softshape/softshape) to the source tree.
  fs::path dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  // Installed: <prefix>/bin/softshape and <prefix>/share/softshape/python/plot_experiment.py.
  const fs::path installed = fs::path("share") / "softshape" / rel;
  for (int up = 0; up < 6 && !ec && !dir.empty(); ++up, dir = dir.parent_path()) {
    if (fs::exists(dir / rel, ec)) return (dir / rel).string();
    if (fs::exists(dir / installed, ec)) return (dir / installed).string();
    if (dir == dir.parent_path()) break;
  }
  return {};
}

void progressBar(const std::string& label, std::size_t done, std::size_t total) {
  const int width = 30;
  const int filled = static_cast<int>(static_cast<double>(width) * static_cast<double>(done) /
                                      static_cast<double>(total));
  std::fprintf(stderr,
               "\r  %-4s [%s%s] %zu/%zu",
               label.c_str(),
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(),
               done,
               total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

int runExperiment(const ExperimentArgs& a) {
  namespace ex = softshape::experiment;
  // Which specs: built-in ids (with the M1/M2 variant from --robot) or a file.
  std::vector<ex::ExperimentSpec> specs;
  std::vector<std::string> ids;
  const bool spec_file = a.experiment.size() > 5 &&
                         (a.experiment.ends_with(".yaml") || a.experiment.ends_with(".yml"));
  // A flag that would have no effect is an error rather than silently dropped.
  if (a.print_spec) {
    if (spec_file)
      return fail("option --print-spec: prints built-in specs only (not " + a.experiment + ")");
    for (const char* flag : {"--out",
                             "--jobs",
                             "--no-plots",
                             "--no-logs",
                             "--python",
                             "--plot-script",
                             "--path",
                             "--force",
                             "--variant"})
      if (a.isGiven(flag))
        return fail(std::string("option ") + flag + ": has no effect with --print-spec");
  }
  if (a.no_plots)
    for (const char* flag : {"--python", "--plot-script"})
      if (a.isGiven(flag))
        return fail(std::string("option ") + flag + ": has no effect with --no-plots");
  if (a.experiment == "all") {
    ids = ex::builtinExperimentIds();
  } else if (spec_file) {
    auto spec = ex::parseExperimentFile(a.experiment);
    if (!spec) return fail(spec.error().message);
    if (a.isGiven("--variant")) {
      spec = ex::selectVariant(*spec, a.variant);
      if (!spec) return fail(spec.error().message);
    }
    // A spec file names its robot and control path; an explicit flag overrides them, saying so.
    if (a.isGiven("--robot") && a.robot != spec->robot) {
      std::printf(
          "--robot %s overrides the spec's robot %s\n", a.robot.c_str(), spec->robot.c_str());
      spec->robot = a.robot;
    }
    if (a.isGiven("--path")) {
      const auto name = [](ex::ControlPath p) {
        return p == ex::ControlPath::kStack ? "stack" : "torque";
      };
      const auto path = a.path == "stack" ? ex::ControlPath::kStack : ex::ControlPath::kTorque;
      if (path != spec->control_path)
        std::printf("--path %s overrides the spec's control path %s\n",
                    a.path.c_str(),
                    name(spec->control_path));
      spec->control_path = path;
    }
    specs.push_back(std::move(*spec));
  } else {
    ids.push_back(a.experiment);
  }
  const std::string robot = specs.empty() ? a.robot : specs.front().robot;
  auto model_or = loadModel(robot);
  if (!model_or)
    return fail((specs.empty() ? "" : specs.front().source + ": robot: ") +
                model_or.error().message);
  const Model& model = *model_or;
  const int m_variant = model.numUnactuated() > 0 ? 2 : 1;  // M1 or M2 spec
  for (const auto& id : ids) {
    auto spec = ex::builtinExperiment(id, m_variant);
    if (!spec) return fail(spec.error().message);
    if (a.isGiven("--variant") && !a.print_spec) {
      spec = ex::selectVariant(*spec, a.variant);
      if (!spec) return fail(spec.error().message);
    }
    spec->robot = a.robot;
    if (a.path == "stack") spec->control_path = ex::ControlPath::kStack;
    if (a.path == "torque") spec->control_path = ex::ControlPath::kTorque;
    if (a.print_spec) {
      std::printf("%s\n", ex::builtinExperimentText(id, m_variant)->c_str());
      continue;
    }
    specs.push_back(std::move(*spec));
  }
  if (a.print_spec) return 0;

  auto backend = ex::experimentBackendFromName(a.backend);
  if (!backend) return fail("option --backend: " + backend.error().message);
  if (*backend == ex::ExperimentBackend::kDevices && a.rig.empty())
    return fail("option --backend devices: give the rig file with --rig rig.yaml");
  if (*backend != ex::ExperimentBackend::kDevices && !a.rig.empty())
    return fail("option --rig: only used with --backend devices");
  for (auto& spec : specs) {
    spec.backend = *backend;
    spec.rig_file = a.rig;
    if (*backend != ex::ExperimentBackend::kSim && spec.control_path != ex::ControlPath::kStack) {
      if (a.isGiven("--path"))
        return fail("option --path torque: the " + a.backend +
                    " backend drives motor currents: it runs the stack path only");
      std::printf(
          "softshape experiment: %s runs on the %s backend: path stack (the spec says "
          "torque)\n",
          spec.id.c_str(),
          a.backend.c_str());
      spec.control_path = ex::ControlPath::kStack;
    }
  }
  if (*backend != ex::ExperimentBackend::kSim)
    std::printf("softshape experiment: %s backend: the cases run one by one in real time\n",
                a.backend.c_str());

  // Every output folder is checked before anything runs: a long campaign is not refused at its end.
  std::vector<Model> spec_models;
  for (const auto& spec : specs) {
    Expected<Model> spec_model =
        spec.robot == robot ? Expected<Model>(model) : loadModel(spec.robot);
    if (!spec_model) return fail(spec.source + ": robot: " + spec_model.error().message);
    if (auto s = ex::checkSpecForModel(spec, *spec_model); !s) return fail(s.message());
    if (auto s = ex::checkReportFolder(reportFolder(a, *spec_model, spec), a.force); !s)
      return fail(s.message());
    spec_models.push_back(std::move(*spec_model));
  }

  // SIGINT/SIGTERM only raise a flag: the running cases finish (a rig case ramps down), the rest
  // are not started, and the report of what completed is written before exit status 3.
  const rt::ScopedStopSignals signals;
  const auto stop_requested = []() { return rt::ScopedStopSignals::pendingSignal() != 0; };
  const bool tty = isatty(fileno(stderr)) != 0;
  const std::string script = a.no_plots ? std::string() : findPlotScript(a);
  int worst = 0;
  const auto campaign_start = std::chrono::steady_clock::now();
  for (std::size_t si = 0; si < specs.size(); ++si) {
    auto& spec = specs[si];
    const Model* spec_model = &spec_models[si];
    if (stop_requested()) {
      std::printf("%s: not run (stopped by %s)\n",
                  spec.id.c_str(),
                  signalName(rt::ScopedStopSignals::pendingSignal()));
      continue;
    }
    ex::CampaignOptions options;
    options.stop_requested = stop_requested;
    options.jobs = a.jobs;
    options.keep_logs = !a.no_logs || !spec.snapshot_times.empty();
    if (tty) {
      const std::string label = spec.id;
      options.on_progress = [label](std::size_t done, std::size_t total) {
        progressBar(label, done, total);
      };
    }
    const auto start = std::chrono::steady_clock::now();
    auto results = ex::runCampaign(*spec_model, spec, options);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto table = ex::makeExperimentTable(*spec_model, spec, results);
    if (!table) return fail(table.error().message);
    std::printf("%s\n", ex::renderText(*table).c_str());
    std::size_t failed = 0;
    for (const auto& r : results) failed += r.ok() ? 0u : 1u;
    const std::string dir = reportFolder(a, *spec_model, spec);
    ex::ReportFiles files;
    files.logs = !a.no_logs;
    files.replace = a.force;
    const int signo = rt::ScopedStopSignals::pendingSignal();
    if (signo != 0) files.interrupted_by = signalName(signo);
    if (auto s = ex::writeExperimentReport(dir, *spec_model, spec, results, *table, files); !s)
      return fail(s.message(), kExitWriteFailed);
    std::size_t not_completed = 0;
    for (const auto& r : results)
      not_completed +=
          r.status == ex::CaseStatus::kNotRun || r.status == ex::CaseStatus::kInterrupted ? 1u : 0u;
    std::printf("  %zu cases (%zu failed) in %.2f s; tables, logs and summary in %s\n",
                results.size(),
                failed - not_completed,
                wall,
                dir.c_str());
    if (signo != 0) {
      std::printf(
          "  stopped by %s: %zu of %zu cases completed (summary.json: \"complete\": false)\n",
          signalName(signo),
          results.size() - not_completed,
          results.size());
    }
    if (failed > not_completed) worst = kExitFailed;
    if (!a.no_plots && stop_requested()) {
      std::printf("  plots skipped: stopped by %s\n",
                  signalName(rt::ScopedStopSignals::pendingSignal()));
    } else if (!a.no_plots) {
      std::error_code ec;
      if (script.empty()) {
        std::printf("  plots skipped: python/plot_experiment.py not found (--plot-script)\n");
      } else if (!std::filesystem::exists(a.python, ec)) {
        std::printf("  plots skipped: %s not found\n", a.python.c_str());
      } else {
        const std::string cmd = fmt::format("'{}' '{}' '{}'", a.python, script, dir);
        const int rc = std::system(cmd.c_str());
        // std::system ignores SIGINT while the script runs; a Ctrl-C that ended the script stops
        // the campaign as it would have stopped it here.
        if (rc != -1 && WIFSIGNALED(rc) && (WTERMSIG(rc) == SIGINT || WTERMSIG(rc) == SIGTERM))
          (void)std::raise(WTERMSIG(rc));
        if (rc != 0)
          std::printf(
              "  plots skipped or incomplete (plot script exit status %d; is "
              "python3-matplotlib installed?)\n",
              rc);
        else
          std::printf("  plots in %s/plots\n", dir.c_str());
      }
    }
#ifdef SOFTSHAPE_HAVE_VIEWER
    if (!stop_requested()) std::printf("  %s\n", viewer::writeExperimentViewer(dir).c_str());
#endif
    std::printf("\n");
  }
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - campaign_start).count();
  if (specs.size() > 1) std::printf("campaign: %zu experiments in %.2f s\n", specs.size(), total);
  if (const int signo = rt::ScopedStopSignals::pendingSignal(); signo != 0) {
    std::fprintf(stderr,
                 "softshape experiment: stopped by %s; the summaries list the completed cases\n",
                 signalName(signo));
    return kExitInterrupted;
  }
  return worst;
}

void addExperimentCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ExperimentArgs>();
  auto* cmd = app.add_subcommand(
      "experiment",
      "The thesis's experiments (SI, M2D, M3D, MG, VP, VI, Vp) on the simulated robot");
  cmd->add_option("experiment",
                  args->experiment,
                  "SI, M2D, M3D, MG, VP, VI, Vp, all, or an experiment YAML file")
      ->required();
  cmd->add_option("--robot",
                  args->robot,
                  "built-in robot (sv1: M1 variant, sv2: M2 variant) or robot YAML file; "
                  "overrides a spec file's")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output folder (<out>/<robot>/<experiment>[-<variant>]/)")
      ->capture_default_str();
  cmd->add_option("--variant",
                  args->variant,
                  "run the spec's named variant (its 'variants:' map; every built-in spec has "
                  "'plain': no deadband, no integral reset, the 5 s records)");
  cmd->add_option("--jobs,-j", args->jobs, "worker threads, ≥ 1 (default: all cores)")
      ->check(integerIn(1));
  cmd->add_option("--backend",
                  args->backend,
                  "where the cases run: sim (the simulated robot, default), virtual (the emulated "
                  "rig through the real drivers, real time) or devices (the rig of --rig)")
      ->capture_default_str()
      ->check(oneOf({"sim", "virtual", "devices"}));
  cmd->add_option("--rig", args->rig, "rig.yaml of --backend devices (docs/rig.md)");
  cmd->add_option("--path",
                  args->path,
                  "control path: torque (ideal τ_a, default of built-in specs) or stack "
                  "(ControlStack: sensors, allocation, motor currents); overrides a spec file's")
      ->check(oneOf({"torque", "stack"}));
  cmd->add_flag("--no-plots", args->no_plots, "do not run the plot script");
  cmd->add_flag("--no-logs", args->no_logs, "do not write the per-run logs");
  cmd->add_flag("--print-spec", args->print_spec, "print the built-in spec YAML and exit");
  cmd->add_flag("--force",
                args->force,
                "replace the results of an earlier run in the output folder (refused without)");
  cmd->add_option("--python", args->python, "Python interpreter for the plots")
      ->capture_default_str();
  cmd->add_option("--plot-script", args->plot_script, "path of python/plot_experiment.py");
  cmd->callback([args, cmd, &exit_code]() {
    args->given.clear();
    for (const auto* opt : cmd->get_options())
      if (opt->count() > 0 && !opt->get_lnames().empty())
        args->given.push_back("--" + opt->get_lnames().front());
    exit_code = runExperiment(*args);
  });
}

const SubcommandRegistrar kRegistrar{30, addExperimentCommand};

}  // namespace
}  // namespace softshape::cli
