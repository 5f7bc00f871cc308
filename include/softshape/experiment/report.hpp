#pragma once
// Reports of one experiment: the results table in the layout of the thesis's Tables IV–VII (with a
// leading Variation column for sweeps and a trailing Status column), and the files of an output
// folder: table.{txt,md,csv}, summary.json (everything the plot script needs), logs/NNN_*.csv
// (every run, CSV with a JSON header line) and backbone.csv (backbone samples for the 3-D views).

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/experiment/report_table.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/model.hpp"

namespace softshape::experiment {

/// The results table: one row per case (and per step of a sequence). Failed cases keep their gains
/// and variation, print "—" for the metrics and their message in the Status column.
[[nodiscard]] Expected<ReportTable> makeExperimentTable(const Model& model,
                                                        const ExperimentSpec& spec,
                                                        std::span<const CaseResult> results);

/// One StepMetrics as summary.json writes it: steady_state_error, settling_time, overshoot,
/// peak_time, rise_time, iae (null where +inf: settling_time is null when not settled), settled,
/// has_overshoot, band, overshoot_resolution, zero_step, initial, target.
[[nodiscard]] nlohmann::json stepMetricsJson(const StepMetrics& metrics);

/// A short file-name-safe slug ("P-SatI-D s_p" → "p-satid-d_s_p").
[[nodiscard]] std::string slug(const std::string& text);

struct ReportFiles {
  bool logs{true};  ///< write logs/NNN_<controller>[_<variation>].csv
  /// An existing `dir` (the results of an earlier run) is replaced as a whole; without it an
  /// existing `dir` is refused. A folder never mixes the files of two runs.
  bool replace{false};
  /// Non-empty when the campaign was stopped by a signal ("SIGINT", "SIGTERM"): summary.json
  /// records it ("complete": false, "interrupted_by") with each case's status.
  std::string interrupted_by{};
  /// More files written into the folder with the others (name, text): a campaign's
  /// campaignFiles() (campaign.hpp).
  std::vector<std::pair<std::string, std::string>> extra{};
};

/// The refusal writeExperimentReport() gives for an existing `dir` without `replace`, or success;
/// callers check it before running so that a long campaign is not refused at the end.
[[nodiscard]] Status checkReportFolder(const std::string& dir, bool replace);

/// Writes the report files into a new folder beside `dir`, then puts it in place of `dir` in one
/// rename (an existing `dir` is swapped out and removed): `dir` holds the complete report of one
/// run or is left as it was. Error names the file that failed and the system's reason.
[[nodiscard]] Status writeExperimentReport(const std::string& dir,
                                           const Model& model,
                                           const ExperimentSpec& spec,
                                           std::span<const CaseResult> results,
                                           const ReportTable& table,
                                           const ReportFiles& files = {});

}  // namespace softshape::experiment
