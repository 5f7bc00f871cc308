// `softshape metrics`: step-response metrics of any softshape run log (docs/log-format.md). The
// set-point steps are read from the ref_<c> columns (a new step starts at the first row whose
// reference differs from the previous row's); each coordinate of each step gets the metrics the
// experiment runner computes (experiment::defaultStepOptions, docs/metrics.md) on its q_<c> column.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "softshape/experiment/metrics.hpp"
#include "softshape/experiment/report.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

namespace ex = experiment;

struct MetricsArgs {
  std::string log;
  std::string robot;
  bool json{false};
};

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape metrics: %s\n", message.c_str());
  return 2;
}

/// The set-points of the log: row 0's reference, then every row whose reference differs from the
/// previous row's (exact comparison: the loop logs a piecewise-constant q̄).
Expected<std::vector<ex::SetPoint>> setPointsOf(const runlog::LogFile& log,
                                                const runlog::ColumnLayout& layout,
                                                const Model& model) {
  const runlog::Table& table = log.table;
  std::vector<ex::SetPoint> setpoints;
  VectorX previous(model.nq);
  VectorX current(model.nq);
  for (int i = 0; i < table.rows; ++i) {
    for (int k = 0; k < model.nq; ++k) {
      const int col = layout.ref[static_cast<std::size_t>(k)];
      current[k] = table.at(i, col);
      if (!std::isfinite(current[k]))
        return Error{fmt::format("{}: row {}: column '{}': {} is not a finite reference",
                                 log.path,
                                 i + 2,
                                 table.columns[static_cast<std::size_t>(col)],
                                 current[k])};
    }
    if (i == 0 || current != previous) setpoints.push_back({table.at(i, layout.t), current});
    previous = current;
  }
  return setpoints;
}

std::string unitOf(const Model& model, int k) {
  return model.isAngle(k) ? "rad" : "m";
}

/// A percentage (%.3f), or for a zero-size step the absolute value (%.3g, unit in the note).
std::string percentOrAbsolute(double value, bool zero_step) {
  return zero_step ? fmt::format("{:.3g}", value) : fmt::format("{:.3f}", value);
}

std::string seconds(double value) {
  return std::isfinite(value) ? fmt::format("{:.3f}", value) : std::string("-");
}

void printTable(const Model& model,
                const runlog::LogFile& log,
                const std::vector<ex::SequenceStepMetrics>& steps,
                const ex::StepResponseOptions& rules) {
  std::printf("softshape metrics: %s, robot %s, %d rows, %zu step%s\n",
              log.path.c_str(),
              model.name.c_str(),
              log.table.rows,
              steps.size(),
              steps.size() == 1 ? "" : "s");
  std::printf("  %4s %-8s %12s %12s %14s %12s %12s\n",
              "step",
              "coord",
              "target",
              "ss error %",
              "settling [s]",
              "overshoot %",
              "peak [s]");
  for (const auto& step : steps) {
    for (int k = 0; k < model.nq; ++k) {
      const ex::StepMetrics& m = step.coordinates[static_cast<std::size_t>(k)];
      const std::string note =
          m.zero_step ? "  zero-size step: error, overshoot in " + unitOf(model, k) : "";
      std::printf("  %4zu %-8s %12.6g %12s %14s %12s %12s%s\n",
                  step.index + 1,
                  model.coordinateName(k).c_str(),
                  m.target,
                  percentOrAbsolute(m.steady_state_error, m.zero_step).c_str(),
                  m.settled ? seconds(m.settling_time).c_str() : "not settled",
                  percentOrAbsolute(m.overshoot, m.zero_step).c_str(),
                  seconds(m.peak_time).c_str(),
                  note.c_str());
    }
  }
  std::printf(
      "  settled: within ±%g %% of the step around the target from the settling time to the end of "
      "the step (at least its last %g %%); overshoot up to %g %% of the step counts as none; peak "
      "time without overshoot = settling time, '-' when not settled (docs/metrics.md)\n",
      100.0 * rules.band_fraction,
      100.0 * rules.steady_state_fraction,
      100.0 * rules.overshoot_resolution);
}

nlohmann::json toJson(const Model& model,
                      const runlog::LogFile& log,
                      const std::vector<ex::SequenceStepMetrics>& steps) {
  nlohmann::json j = nlohmann::json::object();
  j["log"] = log.path;
  j["robot"] = model.name;
  j["rows"] = log.table.rows;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& step : steps) {
    nlohmann::json s = nlohmann::json::object();
    s["step"] = step.index + 1;
    s["t_start"] = step.t_start;
    s["t_end"] = step.t_end;
    s["target"] = std::vector<double>(step.target.data(), step.target.data() + step.target.size());
    nlohmann::json coords = nlohmann::json::array();
    for (int k = 0; k < model.nq; ++k) {
      nlohmann::json c = ex::stepMetricsJson(step.coordinates[static_cast<std::size_t>(k)]);
      c["coordinate"] = model.coordinateName(k);
      c["unit"] = unitOf(model, k);
      coords.push_back(std::move(c));
    }
    s["coordinates"] = std::move(coords);
    out.push_back(std::move(s));
  }
  j["steps"] = std::move(out);
  return j;
}

int runMetrics(const MetricsArgs& a, const CLI::App& cmd) {
  auto log = runlog::readLog(a.log);
  if (!log) return fail(log.error().message);
  const std::string sidecar = runlog::sidecarPath(a.log);
  std::string logged_robot;
  if (const auto it = log->metadata.find("robot"); it != log->metadata.end() && it->is_string())
    logged_robot = it->get<std::string>();
  std::string robot = logged_robot;
  if (cmd.count("--robot") > 0) {
    if (!logged_robot.empty() && logged_robot != a.robot)
      std::fprintf(stderr,
                   "softshape metrics: --robot %s overrides the log's robot %s\n",
                   a.robot.c_str(),
                   logged_robot.c_str());
    robot = a.robot;
  }
  if (robot.empty())
    return fail(fmt::format("{}: which robot? give --robot, or a sidecar {} with a \"robot\" key{}",
                            a.log,
                            sidecar,
                            log->legacy ? " (an old-format log)" : ""));
  auto model_or = loadModel(robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;

  // The reference first: a log without ref_ columns cannot be segmented into steps.
  const std::string legacy_note =
      log->legacy ? " (an old-format log: metrics need the standard columns, docs/log-format.md)"
                  : "";
  for (const unsigned groups : {unsigned{runlog::kReference}, runlog::kTime | runlog::kState}) {
    auto found = runlog::findColumns(log->table, model, groups, a.log);
    if (!found) return fail(found.error().message + legacy_note);
  }
  auto layout = runlog::findColumns(
      log->table, model, runlog::kTime | runlog::kState | runlog::kReference, a.log);
  if (!layout) return fail(layout.error().message);
  const runlog::Table& table = log->table;
  if (table.rows < 2)
    return fail(fmt::format(
        "{}: {} row{}: expected at least 2", a.log, table.rows, table.rows == 1 ? "" : "s"));

  auto setpoints = setPointsOf(*log, *layout, model);
  if (!setpoints) return fail(setpoints.error().message);
  std::vector<double> times(static_cast<std::size_t>(table.rows));
  MatrixX values(table.rows, model.nq);
  for (int i = 0; i < table.rows; ++i) {
    times[static_cast<std::size_t>(i)] = table.at(i, layout->t);
    for (int k = 0; k < model.nq; ++k)
      values(i, k) = table.at(i, layout->q[static_cast<std::size_t>(k)]);
  }
  const std::vector<ex::StepResponseOptions> options = ex::defaultStepOptions(model);
  auto steps = ex::computeSequenceMetrics(times, values, *setpoints, options);
  if (!steps) return fail(a.log + ": " + steps.error().message);

  if (a.json) {
    std::printf("%s\n", toJson(model, *log, *steps).dump(2).c_str());
  } else {
    printTable(model, *log, *steps, options.front());
  }
  return 0;
}

void addMetricsCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MetricsArgs>();
  auto* cmd = app.add_subcommand(
      "metrics",
      "Step metrics of a run log (steady-state error, settling time, overshoot, peak time)");
  cmd->add_option("log", args->log, "run log (CSV; robot from its <log>.json sidecar)")->required();
  cmd->add_option(
      "--robot",
      args->robot,
      "built-in robot (sv1, sv1_rig, sv2) or robot YAML file; default: the sidecar's robot");
  cmd->add_flag("--json", args->json, "print the metrics as JSON");
  cmd->callback([args, cmd, &exit_code]() { exit_code = runMetrics(*args, *cmd); });
}

const SubcommandRegistrar kRegistrar{35, addMetricsCommand};
}  // namespace

}  // namespace softshape::cli
