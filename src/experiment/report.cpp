// Experiment tables and report files.
#include "softshape/experiment/report.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include "softshape/runlog/log.hpp"

namespace softshape::experiment {
namespace {

double first(const VectorX& v) {
  return v.size() > 0 ? v[0] : 0.0;
}

nlohmann::json number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string logName(const CaseResult& r) {
  std::string name = fmt::format("{:03d}_{}", r.spec.index, slug(r.spec.controller.label));
  if (!r.spec.variation.empty()) name += "_" + slug(r.spec.variation);
  return "logs/" + name + ".csv";
}

/// Removes a staging folder unless released.
class StagingFolder {
 public:
  explicit StagingFolder(std::filesystem::path path) : path_(std::move(path)) {}
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;
  StagingFolder(StagingFolder&&) = delete;
  StagingFolder& operator=(StagingFolder&&) = delete;
  ~StagingFolder() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  void release() noexcept { path_.clear(); }

 private:
  std::filesystem::path path_;
};

/// Puts `staging` in place of `dir`: renamed when `dir` does not exist, else swapped with it
/// atomically (renameat2 RENAME_EXCHANGE) and the old folder removed; where the filesystem cannot
/// swap, `dir` is first renamed aside.
Status putInPlace(const std::filesystem::path& staging, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    if (std::rename(staging.c_str(), dir.c_str()) != 0)
      return Error{fmt::format("{}: cannot rename the new report folder into place: {}",
                               dir.string(),
                               std::strerror(errno))};
    return {};
  }
  if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(staging, ec);  // now the earlier run's folder
    return {};
  }
  const fs::path aside = staging.string() + ".old";
  if (std::rename(dir.c_str(), aside.c_str()) != 0)
    return Error{fmt::format(
        "{}: cannot move the earlier run's folder aside: {}", dir.string(), std::strerror(errno))};
  if (std::rename(staging.c_str(), dir.c_str()) != 0) {
    const int err = errno;
    (void)std::rename(aside.c_str(), dir.c_str());
    return Error{fmt::format("{}: cannot rename the new report folder into place: {}",
                             dir.string(),
                             std::strerror(err))};
  }
  fs::remove_all(aside, ec);
  return {};
}

}  // namespace

Status checkReportFolder(const std::string& dir, bool replace) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::symlink_status(dir, ec);
  if (ec || !fs::exists(st)) return {};
  if (!fs::is_directory(st)) return Error{fmt::format("{}: exists and is not a folder", dir)};
  if (!replace)
    return Error{
        fmt::format("{}: exists (the results of an earlier run); give --force to replace "
                    "it or --out to write elsewhere",
                    dir)};
  return {};
}

nlohmann::json stepMetricsJson(const StepMetrics& m) {
  return {{"steady_state_error", number(m.steady_state_error)},
          {"settling_time", number(m.settling_time)},
          {"overshoot", number(m.overshoot)},
          {"peak_time", number(m.peak_time)},
          {"rise_time", number(m.rise_time)},
          {"iae", number(m.iae)},
          {"settled", m.settled},
          {"has_overshoot", m.has_overshoot},
          {"band", m.band},
          {"overshoot_resolution", m.overshoot_resolution},
          {"zero_step", m.zero_step},
          {"initial", m.initial},
          {"target", m.target}};
}

std::string slug(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto ch = static_cast<unsigned char>(c);
    if (std::isalnum(ch) != 0 || ch == '-' || ch == '.') {
      out += static_cast<char>(std::tolower(ch));
    } else if (ch == '+') {
      out += "p";
    } else if (!out.empty() && out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.empty() ? std::string("case") : out;
}

Expected<ReportTable> makeExperimentTable(const Model& model,
                                          const ExperimentSpec& spec,
                                          std::span<const CaseResult> results) {
  const auto num_segments = static_cast<std::size_t>(model.num_segments);
  std::vector<ControllerResult> rows;
  std::vector<const CaseResult*> row_case;
  const bool sequence = spec.reference.size() > 1;
  for (const auto& r : results) {
    const std::size_t steps = r.ok() ? r.segments.size() : spec.reference.size();
    for (std::size_t k = 0; k < steps; ++k) {
      ControllerResult row;
      row.controller = r.spec.controller.label;
      if (sequence) row.step = std::to_string(k + 1);
      row.k_p = first(r.spec.controller.kp);
      row.k_d = first(r.spec.controller.kd);
      row.k_i = first(r.spec.controller.ki);
      if (r.spec.controller.law == "psatid-poly") row.p = r.spec.controller.p;
      if (r.ok())
        row.segments = r.segments[k];
      else
        row.segments.assign(num_segments, StepMetrics{});
      rows.push_back(std::move(row));
      row_case.push_back(&r);
    }
  }
  ControllerTableOptions options;
  options.title = fmt::format(
      "{} — {} on {}{}{}",
      spec.id,
      spec.title.empty() ? std::string("controller results") : spec.title,
      model.name,
      spec.variant.empty() ? std::string() : fmt::format(", variant {}", spec.variant),
      spec.sweep.kind == SweepKind::kNone ? std::string()
                                          : fmt::format(" (sweep: {})", toString(spec.sweep.kind)));
  auto base = makeControllerTable(rows, options);
  if (!base) return base.error();

  // Wrap: [Variation] + base columns + Status; blank the metrics of failed cases.
  ReportTable table(base->title());
  const bool campaign = !spec.campaign.factors.empty();
  const bool sweep = spec.sweep.kind != SweepKind::kNone || campaign;
  if (sweep) {
    const char* header = campaign                                      ? "Scenario"
                         : spec.sweep.kind == SweepKind::kProportional ? "ΔK_P"
                         : spec.sweep.kind == SweepKind::kIntegral     ? "ΔK_I"
                         : spec.sweep.kind == SweepKind::kGoal         ? "Goal"
                                                                       : "p value";
    table.addColumn({header, "", "", {}, Align::kLeft});
  }
  std::size_t first_metric = 0;
  for (std::size_t c = 0; c < base->columns().size(); ++c) {
    table.addColumn(base->columns()[c]);
    if (base->columns()[c].header == "p") first_metric = c + 1;
  }
  // Stack path: ticks in which an actuator limit bound, per kind (docs/actuators.md).
  const bool stack = spec.control_path == ControlPath::kStack;
  if (stack) {
    const NumberFormat integer{NumberFormat::Kind::kInteger, 0};
    for (const char* kind : {"current", "tension", "speed"})
      table.addColumn({kind, "", "Saturated ticks", integer, Align::kRight});
  }
  table.addColumn({"Status", "", "", {}, Align::kLeft});
  for (std::size_t i = 0; i < base->rows().size(); ++i) {
    const CaseResult& r = *row_case[i];
    std::vector<Cell> cells;
    if (sweep) cells.emplace_back(r.spec.variation);
    for (std::size_t c = 0; c < base->rows()[i].size(); ++c) {
      if (!r.ok() && c >= first_metric)
        cells.emplace_back(std::monostate{});
      else
        cells.push_back(base->rows()[i][c]);
    }
    if (stack) {
      // Counts over the whole run (a sequence's rows repeat them).
      if (r.saturation) {
        cells.emplace_back(static_cast<double>(r.saturation->current));
        cells.emplace_back(static_cast<double>(r.saturation->tension));
        cells.emplace_back(static_cast<double>(r.saturation->speed));
      } else {
        cells.insert(cells.end(), 3, Cell{std::monostate{}});
      }
    }
    std::string status = r.ok() ? std::string("ok") : std::string(toString(r.status));
    if (!r.message.empty()) status += ": " + r.message;
    cells.emplace_back(status);
    if (auto s = table.addRow(std::move(cells)); !s) return Error{s.message()};
  }
  return table;
}

Status writeExperimentReport(const std::string& dir_text,
                             const Model& model,
                             const ExperimentSpec& spec,
                             std::span<const CaseResult> results,
                             const ReportTable& table,
                             const ReportFiles& files) {
  namespace fs = std::filesystem;
  if (auto s = checkReportFolder(dir_text, files.replace); !s) return s;
  std::error_code ec;
  const fs::path final_dir = fs::path(dir_text).lexically_normal();
  const fs::path parent = final_dir.has_parent_path() ? final_dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec)
    return Error{fmt::format("{}: cannot create the folder ({})", parent.string(), ec.message())};
  std::string templ = (parent / ("." + final_dir.filename().string() + ".partial.XXXXXX")).string();
  if (::mkdtemp(templ.data()) == nullptr)
    return Error{
        fmt::format("{}: cannot create a folder beside it: {}", dir_text, std::strerror(errno))};
  StagingFolder staging{fs::path(templ)};
  (void)::chmod(templ.c_str(), 0755);
  const fs::path& dir = staging.path();
  fs::create_directories(dir / "logs", ec);
  if (ec) return Error{fmt::format("{}: cannot create the folder ({})", dir_text, ec.message())};
  // Errors name the final path (the staging folder is removed on failure).
  const auto finalPath = [&](Status s) -> Status {
    std::string m = s.message();
    const std::string staged = dir.string();
    for (auto at = m.find(staged); at != std::string::npos; at = m.find(staged, at))
      m.replace(at, staged.size(), dir_text);
    return Error{m};
  };
  const auto write = [&](const std::string& name, const std::string& text) -> Status {
    if (auto s = runlog::writeTextFile((dir / name).string(), text); !s) return finalPath(s);
    return {};
  };
  if (auto s = write("table.txt", renderText(table)); !s) return s;
  if (auto s = write("table.md", renderMarkdown(table)); !s) return s;
  if (auto s = write("table.csv", renderCsv(table)); !s) return s;

  nlohmann::json summary;
  summary["experiment"] = spec.id;
  summary["title"] = spec.title;
  summary["robot"] = model.name;
  summary["source"] = spec.source;
  summary["variant"] =
      spec.variant.empty() ? nlohmann::json(nullptr) : nlohmann::json(spec.variant);
  summary["sweep"] = toString(spec.sweep.kind);
  summary["duration"] = spec.duration;
  summary["control_rate"] = spec.control_rate;
  summary["seed"] = spec.seed;
  summary["target_coordinates"] =
      spec.target_coordinates == TargetCoordinates::kPassive ? "passive" : "actuated";
  std::size_t completed = 0;
  for (const auto& r : results)
    completed += r.status != CaseStatus::kNotRun && r.status != CaseStatus::kInterrupted ? 1u : 0u;
  summary["complete"] = completed == results.size() && files.interrupted_by.empty();
  summary["interrupted_by"] =
      files.interrupted_by.empty() ? nlohmann::json(nullptr) : nlohmann::json(files.interrupted_by);
  summary["cases_completed"] = completed;
  summary["cases_total"] = results.size();
  std::vector<std::string> coords, segments;
  for (int k = 0; k < model.nq; ++k) coords.push_back(model.coordinateName(k));
  for (const auto& s : model.segments) segments.push_back(s.name);
  summary["coordinates"] = coords;
  summary["segments"] = segments;
  summary["unactuated_indices"] = model.unactuated_indices;
  summary["actuated_indices"] = model.actuated_indices;
  nlohmann::json cases = nlohmann::json::array();
  std::string backbone = "case,time,point,x,y,z\n";
  for (const auto& r : results) {
    nlohmann::json c;
    c["index"] = r.spec.index;
    c["controller"] = r.spec.controller.label;
    c["law"] = r.spec.controller.law;
    c["controller_index"] = r.spec.controller_index;
    c["variation"] = r.spec.variation;
    c["variation_value"] = r.spec.variation_value;
    c["kp"] = first(r.spec.controller.kp);
    c["kd"] = first(r.spec.controller.kd);
    c["ki"] = first(r.spec.controller.ki);
    c["p"] = r.spec.controller.p;
    c["deadband"] =
        std::vector<double>(r.spec.controller.deadband.begin(), r.spec.controller.deadband.end());
    c["reset_integral"] = r.spec.controller.reset_integral;
    c["seed"] = r.spec.seed;
    if (!spec.campaign.factors.empty()) {
      nlohmann::json factors = nlohmann::json::object();
      for (std::size_t i = 0; i < spec.campaign.factors.size() && i < r.spec.factor_values.size();
           ++i)
        factors[spec.campaign.factors[i].path] = r.spec.factor_values[i];
      c["scenario"] = r.spec.scenario;
      c["factors"] = factors;
    }
    c["status"] = toString(r.status);
    c["message"] = r.message;
    c["wall_time"] = r.wall_time;
    c["ticks"] = r.loop.ticks;
    if (r.saturation)
      c["saturated_ticks"] = {{"current", r.saturation->current},
                              {"tension", r.saturation->tension},
                              {"speed", r.saturation->speed}};
    else
      c["saturated_ticks"] = nullptr;
    if (files.logs && r.log.rows > 0) {
      const std::string name = logName(r);
      nlohmann::json extra = caseMetadata(model, spec, r.spec);
      extra["experiment"] = spec.id;
      extra["controller"] = r.spec.controller.label;
      extra["law"] = r.spec.controller.law;
      extra["variation"] = r.spec.variation;
      extra["kp"] = first(r.spec.controller.kp);
      extra["kd"] = first(r.spec.controller.kd);
      extra["ki"] = first(r.spec.controller.ki);
      extra["p"] = r.spec.controller.p;
      extra["status"] = toString(r.status);
      if (Status st = runlog::writeLog((dir / name).string(), r.log, extra); !st)
        return finalPath(st);
      c["log"] = name;
    }
    nlohmann::json setpoints = nlohmann::json::array();
    for (const auto& sp : r.setpoints) {
      setpoints.push_back(
          {{"time", sp.time},
           {"target", std::vector<double>(sp.target.data(), sp.target.data() + sp.target.size())}});
    }
    c["setpoints"] = setpoints;
    nlohmann::json steps = nlohmann::json::array();
    for (std::size_t k = 0; k < r.segments.size(); ++k) {
      nlohmann::json step;
      step["t_start"] = r.steps[k].t_start;
      step["t_end"] = r.steps[k].t_end;
      nlohmann::json seg = nlohmann::json::array();
      for (const auto& m : r.segments[k]) seg.push_back(stepMetricsJson(m));
      step["segments"] = seg;
      nlohmann::json coord = nlohmann::json::array();
      for (const auto& m : r.steps[k].coordinates) coord.push_back(stepMetricsJson(m));
      step["coordinates"] = coord;
      steps.push_back(step);
    }
    c["steps"] = steps;
    for (const auto& b : r.backbones) {
      for (Index p = 0; p < b.points.cols(); ++p)
        backbone += fmt::format("{},{:.6g},{},{:.9g},{:.9g},{:.9g}\n",
                                r.spec.index,
                                b.time,
                                p,
                                b.points(0, p),
                                b.points(1, p),
                                b.points(2, p));
    }
    cases.push_back(c);
  }
  summary["cases"] = cases;
  if (auto s = write("backbone.csv", backbone); !s) return s;
  if (auto s = write("summary.json", summary.dump(1) + "\n"); !s) return s;
  for (const auto& [name, text] : files.extra)
    if (auto s = write(name, text); !s) return s;
  if (auto s = putInPlace(dir, final_dir); !s) return s;
  staging.release();
  return {};
}

}  // namespace softshape::experiment
