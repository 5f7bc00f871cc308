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

#include "softshape/core/read_file.hpp"
#include "softshape/experiment/campaign.hpp"
#include "softshape/experiment/mpi_runner.hpp"
#include "softshape/experiment/report.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/robot_file.hpp"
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
  // Campaigns at scale (docs/scaling.md).
  std::string shard;               ///< --shard i/N, empty = every case
  bool resume{false};              ///< --resume: run only the cases the journal lacks
  long case_index{-1};             ///< --case INDEX, −1 = every case
  long draws{0};                   ///< --draws N, 0 = the spec's
  bool mpi{false};                 ///< --mpi: the master–worker runner over MPI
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
std::string findScript(const std::string& given, const char* env_name, const char* file) {
  namespace fs = std::filesystem;
  if (!given.empty()) return given;
  if (const char* env = std::getenv(env_name)) return env;
  std::error_code ec;
  const fs::path rel = fs::path("python") / file;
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

std::string findPlotScript(const ExperimentArgs& a) {
  return findScript(a.plot_script, "SOFTSHAPE_PLOT_SCRIPT", "plot_experiment.py");
}

/// python/plot_campaign.py, found like the experiment plot script
/// ($SOFTSHAPE_CAMPAIGN_PLOT_SCRIPT).
std::string findCampaignPlotScript() {
  return findScript({}, "SOFTSHAPE_CAMPAIGN_PLOT_SCRIPT", "plot_campaign.py");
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

// ---- Campaigns at scale: --shard, --case, --resume, --mpi (docs/scaling.md) ----

/// Any of the flags that make a run a campaign run (journal, campaign.json, cases.jsonl).
bool scaleFlags(const ExperimentArgs& a) {
  return !a.shard.empty() || a.resume || a.case_index >= 0 || a.mpi || a.draws > 0;
}

struct CampaignRun {
  std::vector<experiment::CaseResult> results;  ///< the slice's cases in index order
  std::optional<experiment::CaseJournal> journal;
  nlohmann::json meta;
  std::size_t reused{0};  ///< cases taken from an earlier run (--resume)
};

/// Runs the slice of `spec` the flags ask for, journaling each finished case, reusing with
/// --resume the cases an earlier run of the same campaign left in `dir` or in the journal.
Expected<CampaignRun> runAtScale(const ExperimentArgs& a,
                                 const Model& model,
                                 const experiment::ExperimentSpec& spec,
                                 const experiment::CampaignSource& source,
                                 const std::string& dir,
                                 experiment::CampaignOptions options,
                                 const experiment::MpiSession* session) {
  namespace ex = softshape::experiment;
  const std::vector<ex::CaseSpec> cases = ex::expandCases(spec);
  ex::Shard shard;
  if (!a.shard.empty()) shard = *ex::parseShard(a.shard);
  if (a.case_index >= 0) {
    if (static_cast<std::size_t>(a.case_index) >= cases.size())
      return Error{
          fmt::format("option --case: value {}: expected a case index in [0, {}] ({} has {} cases)",
                      a.case_index,
                      cases.size() - 1,
                      spec.source,
                      cases.size())};
    shard = ex::Shard{static_cast<std::size_t>(a.case_index), cases.size()};
  }
  CampaignRun run;
  const std::string fingerprint = ex::campaignFingerprint(spec);
  run.meta = ex::campaignMeta(spec, source, shard, cases.size());
  auto journal = ex::CaseJournal::open(ex::CaseJournal::pathFor(dir), fingerprint, a.resume);
  if (!journal) return journal.error();
  run.journal = std::move(*journal);
  std::map<std::size_t, nlohmann::json> done;
  if (a.resume) {
    std::error_code ec;
    if (std::filesystem::exists(std::filesystem::path(dir) / "campaign.json", ec)) {
      auto folder = ex::readCampaignFolder(dir);
      if (!folder) return folder.error();
      const std::string theirs = folder->meta.value("fingerprint", std::string());
      if (theirs != fingerprint)
        return Error{fmt::format(
            "option --resume: {}: results of another campaign (fingerprint {}, this one {}): "
            "expected the folder of this campaign, or --force to replace it",
            dir,
            theirs,
            fingerprint)};
      for (auto& rec : folder->records) {
        const std::size_t index = rec.value("index", cases.size());
        done[index] = std::move(rec);
      }
    }
    for (const auto& [index, rec] : run.journal->loaded()) done[index] = rec;
  }
  const std::vector<std::size_t> slice = ex::shardIndices(cases.size(), shard);
  std::vector<std::size_t> todo;
  for (const std::size_t i : slice)
    if (!done.contains(i)) todo.push_back(i);
  ex::CaseJournal* j = &*run.journal;
  options.on_result = [j](const ex::CaseResult& r) { (void)j->append(ex::caseRecord(r)); };
  std::vector<ex::CaseResult> fresh;
  if (!todo.empty()) {
    options.indices = todo;
    fresh = session != nullptr ? ex::runCampaignMaster(*session, model, spec, options)
                               : ex::runCampaign(model, spec, options);
  } else if (session != nullptr) {
    options.indices = {};
    options.stop_requested = []() { return true; };  // nothing to do: release the workers
    (void)ex::runCampaignMaster(*session, model, spec, options);
  }
  std::size_t k = 0;
  for (const std::size_t i : slice) {
    if (k < fresh.size() && fresh[k].spec.index == i) {
      run.results.push_back(std::move(fresh[k++]));
      continue;
    }
    auto r = ex::caseFromRecord(done.at(i), cases[i]);
    if (!r) return Error{dir + ": " + r.error().message};
    run.results.push_back(std::move(*r));
    ++run.reused;
  }
  return run;
}

int runExperimentOn(const ExperimentArgs& a, const experiment::MpiSession* session, bool& complete);

int runExperiment(const ExperimentArgs& a) {
  if (!a.mpi) {
    bool complete = false;
    return runExperimentOn(a, nullptr, complete);
  }
  auto session = experiment::MpiSession::init();
  if (!session) return fail("option --mpi: " + session.error().message);
  // Only rank 0 reports; the workers' output would repeat it.
  if ((*session)->rank() != 0) (void)std::freopen("/dev/null", "w", stdout);
  bool complete = false;
  const int code = runExperimentOn(a, session->get(), complete);
  // A rank that stops before the job's end would leave the others waiting: end them all.
  if (!complete && (*session)->size() > 1) (*session)->abort(code == 0 ? kExitFailed : code);
  return code;
}

int runExperimentOn(const ExperimentArgs& a,
                    const experiment::MpiSession* session,
                    bool& complete) {
  namespace ex = softshape::experiment;
  std::vector<ex::CampaignSource> sources;  // spec text and source of each spec (campaign.json)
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
    auto spec_text = readFileBounded(a.experiment, kMaxYamlFileBytes, "experiment file");
    if (!spec_text) return fail(spec_text.error().message);
    sources.push_back({*spec_text, spec->source, spec->variant, {}, {}, 0});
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
    sources.push_back(
        {*ex::builtinExperimentText(id, m_variant), spec->source, spec->variant, {}, {}, 0});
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

  // Campaign runs: the flags checked, the robot made absolute (campaign.json names it for merge).
  if (!a.shard.empty())
    if (auto shard = ex::parseShard(a.shard); !shard)
      return fail("option --shard: " + shard.error().message);
  if (!a.shard.empty() && a.case_index >= 0) return fail("option --case: not with --shard");
  std::vector<bool> at_scale(specs.size(), false);
  for (std::size_t si = 0; si < specs.size(); ++si) {
    auto& spec = specs[si];
    if (a.draws > 0) {
      const bool random = std::any_of(spec.campaign.factors.begin(),
                                      spec.campaign.factors.end(),
                                      [](const ex::FactorSpec& f) { return f.axis < 0; });
      if (!random)
        return fail(
            fmt::format("option --draws: {} has no random factors (campaign.random)", spec.source));
      spec.campaign.draws = static_cast<std::size_t>(a.draws);
    }
    at_scale[si] = !spec.campaign.empty() || scaleFlags(a);
    if (!at_scale[si]) continue;
    if (*backend != ex::ExperimentBackend::kSim && scaleFlags(a))
      return fail(
          "options --shard, --case, --resume, --mpi: campaigns run on the sim backend only");
    if (!builtinRobotYaml(spec.robot))
      spec.robot = std::filesystem::absolute(spec.robot).lexically_normal().string();
    sources[si].robot = spec.robot;
    sources[si].control_path = spec.control_path;
    sources[si].draws = spec.campaign.draws;
    if (auto s = ex::checkCampaignPaths(spec); !s) return fail(s.message());
  }

  // Every output folder is checked before anything runs: a long campaign is not refused at its end.
  std::vector<Model> spec_models;
  for (std::size_t si = 0; si < specs.size(); ++si) {
    const auto& spec = specs[si];
    Expected<Model> spec_model =
        spec.robot == robot ? Expected<Model>(model) : loadModel(spec.robot);
    if (!spec_model) return fail(spec.source + ": robot: " + spec_model.error().message);
    if (auto s = ex::checkSpecForModel(spec, *spec_model); !s) return fail(s.message());
    const bool replace = a.force || (a.resume && at_scale[si]);
    const bool writer = session == nullptr || session->rank() == 0;
    if (auto s = ex::checkReportFolder(reportFolder(a, *spec_model, spec), replace); writer && !s)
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
    const bool worker = session != nullptr && session->rank() != 0;
    if (worker) {
      // MPI ranks 1…: run what rank 0 sends (it writes every output).
      if (auto s = ex::runCampaignWorker(*session, *spec_model, spec); !s) return fail(s.message());
      continue;
    }
    if (stop_requested()) {
      if (session != nullptr) {
        ex::CampaignOptions none;
        none.stop_requested = []() { return true; };
        (void)ex::runCampaignMaster(*session, *spec_model, spec, none);
      }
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
    const std::string dir = reportFolder(a, *spec_model, spec);
    std::vector<ex::CaseResult> results;
    std::optional<CampaignRun> scaled;
    if (at_scale[si]) {
      auto run = runAtScale(a, *spec_model, spec, sources[si], dir, options, session);
      if (!run) return fail(run.error().message);
      scaled = std::move(*run);
      results = std::move(scaled->results);
      if (scaled->reused > 0)
        std::printf(
            "  --resume: %zu of %zu cases from the earlier run\n", scaled->reused, results.size());
    } else {
      results = ex::runCampaign(*spec_model, spec, options);
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto table = ex::makeExperimentTable(*spec_model, spec, results);
    if (!table) return fail(table.error().message);
    std::printf("%s\n", ex::renderText(*table).c_str());
    std::size_t failed = 0;
    for (const auto& r : results) failed += r.ok() ? 0u : 1u;
    ex::ReportFiles files;
    files.logs = !a.no_logs;
    files.replace = a.force || (a.resume && at_scale[si]);
    if (scaled) files.extra = ex::campaignFiles(*spec_model, spec, results, scaled->meta);
    const int signo = rt::ScopedStopSignals::pendingSignal();
    if (signo != 0) files.interrupted_by = signalName(signo);
    if (auto s = ex::writeExperimentReport(dir, *spec_model, spec, results, *table, files); !s)
      return fail(s.message(), kExitWriteFailed);
    // The report is in place: a complete campaign needs its journal no more.
    if (scaled && signo == 0) scaled->journal->remove();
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
      // A campaign's plots (metric vs factor, distributions, pass maps) are plot_campaign.py's.
      const bool campaign_plots = !spec.campaign.empty();
      const std::string plot = campaign_plots ? findCampaignPlotScript() : script;
      if (plot.empty()) {
        std::printf("  plots skipped: python/%s not found (--plot-script)\n",
                    campaign_plots ? "plot_campaign.py" : "plot_experiment.py");
      } else if (!std::filesystem::exists(a.python, ec)) {
        std::printf("  plots skipped: %s not found\n", a.python.c_str());
      } else {
        const std::string cmd = fmt::format("'{}' '{}' '{}'", a.python, plot, dir);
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
  complete = true;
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
  cmd->add_option("--shard",
                  args->shard,
                  "run the slice i/N of the cases (index mod N = i); softshape merge joins the "
                  "slices' folders");
  cmd->add_option("--case", args->case_index, "run the case of this index alone (0-based)")
      ->check(integerIn(0));
  cmd->add_flag("--resume",
                args->resume,
                "run only the cases an interrupted or killed run of the same campaign lacks");
  cmd->add_option("--draws", args->draws, "Monte-Carlo draws per grid point (campaign.draws)")
      ->check(integerIn(1));
  cmd->add_flag("--mpi",
                args->mpi,
                "run the cases over MPI (mpirun -np N softshape experiment ... --mpi): rank 0 "
                "hands out cases and writes the outputs");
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
