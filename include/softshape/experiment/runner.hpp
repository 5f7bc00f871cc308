#pragma once
// Campaign runner: an ExperimentSpec expands into cases (controller × sweep level); each case is
// one closed-loop run on the digital twin (sim plant with model mismatch, sensor noise, the
// controller on the nominal model) → tick log, per-coordinate/per-step metrics and per-segment
// summaries. A campaign runs the cases on a std::thread pool; every case's randomness comes from
// its own seed (derived from the spec's seed and the case index), and results are stored by case
// index, so they do not depend on the number of jobs or on scheduling. A failing case (bad gains,
// infeasible reference, integrator failure, divergence) carries its message and never stops the
// others.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/experiment/metrics.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/model.hpp"
#include "softshape/runlog/table.hpp"

namespace softshape::experiment {

/// One run of a campaign.
struct CaseSpec {
  std::size_t index{0};             ///< position in the campaign (results are stored in order)
  std::size_t controller_index{0};  ///< into ExperimentSpec::controllers
  std::size_t level_index{0};       ///< into the sweep (0 for kNone)
  ControllerSpec controller;        ///< with the sweep's perturbation applied
  std::vector<SetpointSpec> reference;
  std::string variation;        ///< sweep label, e.g. "-20 %", "(0.3, 0, 0)", "p=5"; empty
  double variation_value{0.0};  ///< numeric sweep value (relative change, goal index, p)
  std::uint64_t seed{0};        ///< this case's seed
  /// Campaign cases: the scenario (grid point × draw; controllers share it) and the value of each
  /// campaign factor (ExperimentSpec::campaign.factors order) in this case.
  std::size_t scenario{0};
  std::vector<double> factor_values;
};

/// Per-case seed: a SplitMix64 mix of the campaign seed and the case index, kept to 53 bits
/// (runlog::kMaxSeed) so that JSON readers (MATLAB, JavaScript) keep it exact.
[[nodiscard]] std::uint64_t caseSeed(std::uint64_t campaign_seed, std::size_t index) noexcept;

/// The cases of an experiment: for each controller, for each sweep level (or, with a campaign,
/// for each scenario: grid point × draw, the grid's first axis slowest). Case index =
/// controller × levels + level; its noise seed caseSeed(seed, index).
[[nodiscard]] std::vector<CaseSpec> expandCases(const ExperimentSpec& spec);

enum class CaseStatus {
  kOk,
  kSetupError,         ///< bad gains, infeasible reference, ...: nothing was simulated
  kIntegratorFailure,  ///< the integrator gave up; the log up to that point is kept
  kDiverged,           ///< the configuration left the divergence bounds; log kept
  kDeviceFault,        ///< virtual or devices backend: the rig faulted (torque off); log kept
  kInterrupted,        ///< stopped by SIGINT/SIGTERM (rig: ramp-down, torque off); log kept
  kNotRun,             ///< not started: the campaign was stopped before this case
};
[[nodiscard]] const char* toString(CaseStatus status) noexcept;

/// Backbone of the robot at one time: 3 × points [m], world frame.
struct BackboneSnapshot {
  double time{0.0};
  Matrix3X points;
};

struct CaseResult {
  CaseSpec spec;
  CaseStatus status{CaseStatus::kOk};
  std::string message;  ///< why the case failed (empty when kOk)
  runlog::Table log;    ///< the run log (runlog's standard columns, docs/log-format.md)
  /// Full targets q̄ (nq) of each set-point (actuated targets, or solved from passive ones).
  std::vector<SetPoint> setpoints;
  /// Metrics per step, one entry per coordinate of q (only when status == kOk).
  std::vector<SequenceStepMetrics> steps;
  /// [step][segment]: combineWorst over the segment's tabulated coordinates.
  std::vector<std::vector<StepMetrics>> segments;
  std::vector<BackboneSnapshot> backbones;
  double wall_time{0.0};  ///< [s], informative only (never used in tables)
  loop::LoopResult loop;  ///< how the closed loop ended (ticks, unusable ticks, workspace exit)
  /// Stack path on the simulated robot: ticks in which an actuator limit bound, per kind
  /// (loop::SimBackend::saturation); empty where not counted (torque path, rig backends).
  std::optional<sim::SaturationCounts> saturation;
  [[nodiscard]] bool ok() const { return status == CaseStatus::kOk; }
};

/// Runs one case. `model` is the nominal (controller) model; the plant gets the spec's mismatch.
/// Never throws for bad input: problems are reported in the result.
[[nodiscard]] CaseResult runCase(const Model& model,
                                 const ExperimentSpec& spec,
                                 const CaseSpec& case_spec);

struct CampaignOptions {
  int jobs{0};  ///< worker threads; 0 = std::thread::hardware_concurrency(); 1 on a rig backend
  /// Called after each finished case with (finished, total), from worker threads but serialised.
  std::function<void(std::size_t, std::size_t)> on_progress{};
  bool keep_logs{true};  ///< false drops the tick logs after the metrics (saves memory)
  /// Polled before each case (from worker threads): once it returns true, the cases not yet
  /// started are marked kNotRun. Running simulated cases finish (they take milliseconds); a rig
  /// case stops on the signal itself (ramp-down) and is marked kInterrupted.
  std::function<bool()> stop_requested{};
  /// The case indices to run (a shard, the cases a resumed campaign still lacks, one --case);
  /// empty = every case. Results come back in this order.
  std::vector<std::size_t> indices{};
  /// Called with each finished case (not the ones marked kNotRun), serialised, from the workers.
  std::function<void(const CaseResult&)> on_result{};
};

/// Runs every case of `spec` on `model`; results in case order.
[[nodiscard]] std::vector<CaseResult> runCampaign(const Model& model,
                                                  const ExperimentSpec& spec,
                                                  const CampaignOptions& options = {});

/// Options of the simulated robot of a case: the spec's integrator and tolerance, the real motor's
/// limits (stack path unless ideal_actuator), sensor noise (state noise on the torque path, IMU
/// noise on the stack path) and the case's seed.
[[nodiscard]] loop::SimBackendOptions simBackendOptions(const ExperimentSpec& spec,
                                                        sim::IntegratorKind integrator,
                                                        std::uint64_t seed);

/// The run-log metadata of one case (docs/log-format.md): robot and its source, spec source and
/// id, control path, backend "sim", integrator and tolerance, seed, rate, duration, controller
/// label, law and gains (per actuated coordinate), mismatch and noise.
[[nodiscard]] nlohmann::json caseMetadata(const Model& model,
                                          const ExperimentSpec& spec,
                                          const CaseSpec& case_spec);

/// The step-response options the runner uses for each coordinate of `model` (one entry per
/// coordinate of q): the band fraction and steady-state window of `metrics`, the band floor (and
/// zero-step threshold and overshoot floor) `angle_floor` on angles and `length_floor` on lengths,
/// the settling reference and the no-overshoot peak of `metrics`. `softshape metrics` uses the same
/// with the default MetricSpec, so a log's metrics match the run's.
[[nodiscard]] std::vector<StepResponseOptions> defaultStepOptions(const Model& model,
                                                                  const MetricSpec& metrics = {});

/// The plant model with the spec's mismatch applied (stiffness, damping, masses scaled).
[[nodiscard]] Model applyMismatch(const Model& model, const MismatchSpec& mismatch);

}  // namespace softshape::experiment
