#pragma once
// Campaigns at scale (docs/experiments.md "Campaigns", docs/scaling.md): the factors of a spec's
// `campaign:` (any numeric field of the spec, its controllers, or the robot file, by path) and
// their Monte-Carlo draws; one record per case (its outcome as JSON, exact to the last bit, so
// that shards, a resumed run and the MPI runner give the tables of one uninterrupted run); the
// campaign's fingerprint (which campaign a shard belongs to); the campaign tables cases.csv and
// factors.csv and the pass summary robustness.json; the journal that makes a campaign resumable.
//
// Setup tier: allocates, returns Expected / Status; nothing throws on bad input.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/model.hpp"

namespace softshape::experiment {

/// What a factor path names.
struct FactorTarget {
  enum class Kind {
    kSpec,        ///< a scalar of the spec: duration, control_rate, rtol, noise.*, mismatch.*, ...
    kReference,   ///< reference[i].target[j]
    kController,  ///< controllers[i|*].kp|kd|ki|deadband[j]|p
    kPlant,       ///< plant.<robot-file path>: the simulated robot only (a model mismatch)
    kRobot,       ///< robot.<robot-file path>: the plant and the controller's model alike
  };
  Kind kind{Kind::kSpec};
  std::string field;   ///< the spec field ("duration", "noise.angle_std") or robot-file path
  int controller{-1};  ///< kController: its index, −1 = every controller ("[*]")
  int element{-1};     ///< vector element ([j]), −1 = every element
  int setpoint{-1};    ///< kReference: the set-point
};

/// Resolves a factor path against `spec` (robot-file paths are checked by checkCampaignPaths). The
/// error names the path and lists the valid spec paths.
[[nodiscard]] Expected<FactorTarget> resolveFactorPath(const std::string& path,
                                                       const ExperimentSpec& spec);

/// The YAML text of the robot a spec runs on (built-in name or file).
[[nodiscard]] Expected<std::string> robotYamlText(const std::string& robot);

/// The numeric fields of a robot file, as factor paths without the plant./robot. prefix
/// ("segments[0].youngs_modulus", "tendons[1].offset[0]", ...).
[[nodiscard]] std::vector<std::string> robotFieldPaths(const std::string& robot_yaml);

/// Checks every factor path of the spec's campaign; a robot-file path that does not exist is
/// refused: "<file>:<line>:<col>: field 'campaign.grid[0].path': value 'plant.segments[3].mass':
/// no such numeric field of robot sv1: expected one of plant.segments[0].rest_length, ...".
[[nodiscard]] Status checkCampaignPaths(const ExperimentSpec& spec);

/// Draw `draw` of a factor's distribution from `seed` (SplitMix64 counter stream, Box–Muller for
/// the normal family, rejection for the truncated normal): the same seed gives the same value on
/// every machine with IEEE doubles.
[[nodiscard]] double drawFactor(const FactorSpec& factor, std::uint64_t seed);

/// The seed of scenario `scenario`'s draws: caseSeed of the campaign seed (salted) and the
/// scenario index (every controller meets the same draws: common random numbers).
[[nodiscard]] std::uint64_t drawSeed(std::uint64_t campaign_seed, std::size_t scenario) noexcept;

/// The spec of one case: the campaign's spec-level factors (duration, noise, mismatch, ...)
/// applied. Controller and reference factors are already in the CaseSpec (expandCases).
[[nodiscard]] Expected<ExperimentSpec> caseExperimentSpec(const ExperimentSpec& spec,
                                                          const CaseSpec& case_spec);

/// The controller's model and the plant's base model (before the spec's mismatch) of a case:
/// `model` for both unless the case varies robot-file fields (robot.*: both; plant.*: the plant).
struct CaseModels {
  Model nominal;
  Model plant;
};
[[nodiscard]] Expected<CaseModels> caseModels(const Model& model,
                                              const ExperimentSpec& spec,
                                              const CaseSpec& case_spec);

/// One case's outcome as JSON (status, message, ticks, saturation, set-points, per-step and
/// per-segment metrics; no log, no backbones); numbers exact (non-finite ones as strings).
[[nodiscard]] nlohmann::json caseRecord(const CaseResult& result);
/// The result back from its record, with `case_spec` (expandCases) as its spec.
[[nodiscard]] Expected<CaseResult> caseFromRecord(const nlohmann::json& record,
                                                  const CaseSpec& case_spec);

/// 16 hex digits: FNV-1a 64 of the canonical JSON of the expanded campaign (every case's
/// controller, reference, factor values and seed; the spec's run settings; the robot's YAML text).
[[nodiscard]] std::string campaignFingerprint(const ExperimentSpec& spec);

/// True when the case meets the spec's criteria (the defaults when the spec sets none).
[[nodiscard]] bool casePasses(const ExperimentSpec& spec, const CaseResult& result);

/// cases.csv: one row per case (index, controller, scenario, each factor's value, seed, status,
/// pass, per segment the worst step's |e_ss| [%], T_s [s], overshoot [%], settled).
[[nodiscard]] std::string casesCsv(const Model& model,
                                   const ExperimentSpec& spec,
                                   std::span<const CaseResult> results);
/// factors.csv: per controller, all cases ("*") and per factor level (grid value, or the
/// quintile bin of a random factor): cases, failed runs, pass fraction, |e_ss| mean/p50/p95,
/// T_s p50/p95, maximum overshoot (worst segment of each case).
[[nodiscard]] std::string factorsCsv(const Model& model,
                                     const ExperimentSpec& spec,
                                     std::span<const CaseResult> results);
/// robustness.json: criteria, and per controller cases, passed, pass fraction, failed runs and
/// the worst case (index, scenario, factor values, status, its worst segment's metrics).
[[nodiscard]] nlohmann::json robustnessSummary(const Model& model,
                                               const ExperimentSpec& spec,
                                               std::span<const CaseResult> results);

/// How a campaign folder's spec is rebuilt by `softshape merge`: the spec text and the command
/// line's choices.
struct CampaignSource {
  std::string spec_text;  ///< the spec file's text (or the built-in spec's)
  std::string source;     ///< its name in messages (file path, experiments/m1_si.yaml)
  std::string variant;    ///< --variant, empty = as written
  std::string robot;      ///< the robot the cases ran on (built-in name or absolute path)
  ControlPath control_path{ControlPath::kTorque};
  std::size_t draws{0};  ///< campaign draws after --draws
};
/// The spec of `source` (parsed, variant selected, robot, path and draws set).
[[nodiscard]] Expected<ExperimentSpec> rebuildSpec(const CampaignSource& source);

/// A slice of a campaign: cases with index % count == index.
struct Shard {
  std::size_t index{0};
  std::size_t count{1};
};
/// Parses "i/N" (0 <= i < N, N >= 1).
[[nodiscard]] Expected<Shard> parseShard(const std::string& text);
/// The case indices of `shard` among `total` cases.
[[nodiscard]] std::vector<std::size_t> shardIndices(std::size_t total, const Shard& shard);

/// campaign.json of a campaign folder.
[[nodiscard]] nlohmann::json campaignMeta(const ExperimentSpec& spec,
                                          const CampaignSource& source,
                                          const Shard& shard,
                                          std::size_t cases_total);

/// The files a campaign adds to its report folder (name, text): campaign.json, cases.jsonl (the
/// records in index order), cases.csv, factors.csv, robustness.json (campaign specs only).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> campaignFiles(
    const Model& model,
    const ExperimentSpec& spec,
    std::span<const CaseResult> results,
    const nlohmann::json& meta);

/// The journal of a running campaign, beside its report folder (`.<name>.journal.jsonl`): a header
/// line with the fingerprint, then one record per finished case, appended as each case ends, so a
/// killed campaign leaves its finished cases behind for --resume.
class CaseJournal {
 public:
  /// `<parent>/.<name>.journal.jsonl` of report folder `dir`.
  [[nodiscard]] static std::string pathFor(const std::string& dir);
  /// Opens the journal. `resume`: keeps an existing journal of the same fingerprint and loads its
  /// records (an existing journal of another campaign is an error); otherwise starts it afresh.
  [[nodiscard]] static Expected<CaseJournal> open(const std::string& path,
                                                  const std::string& fingerprint,
                                                  bool resume);
  CaseJournal(CaseJournal&& other) noexcept;
  CaseJournal& operator=(CaseJournal&& other) noexcept;
  CaseJournal(const CaseJournal&) = delete;
  CaseJournal& operator=(const CaseJournal&) = delete;
  ~CaseJournal();
  /// Appends one record line (one write(2) call).
  Status append(const nlohmann::json& record);
  /// The completed records loaded by open(resume) (statuses other than "not run" and
  /// "interrupted"), by case index.
  [[nodiscard]] const std::vector<std::pair<std::size_t, nlohmann::json>>& loaded() const {
    return loaded_;
  }
  /// Closes and removes the journal (after the report is in place).
  void remove();

 private:
  CaseJournal() = default;
  int fd_{-1};
  std::string path_;
  std::vector<std::pair<std::size_t, nlohmann::json>> loaded_;
};

/// A campaign folder read back: its meta and records.
struct CampaignFolder {
  std::string dir;
  nlohmann::json meta;
  std::vector<nlohmann::json> records;
};
/// Reads campaign.json and cases.jsonl of `dir`.
[[nodiscard]] Expected<CampaignFolder> readCampaignFolder(const std::string& dir);

/// Merges shard folders: same fingerprint (else an error naming both folders and fingerprints),
/// every case exactly once. Returns the rebuilt spec's source and the results in index order.
struct MergedCampaign {
  CampaignSource source;
  ExperimentSpec spec;
  std::vector<CaseResult> results;
  std::string fingerprint;
};
[[nodiscard]] Expected<MergedCampaign> mergeCampaignFolders(std::span<const std::string> dirs);

}  // namespace softshape::experiment
