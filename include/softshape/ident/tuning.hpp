#pragma once
// Controller tuning on the simulator (thesis §IV, Algorithm 1) and an optimiser-based tuner.
//
// Everything works on scalar gains (K_P, K_D, K_I), broadcast to every actuated coordinate, and on
// an Evaluator: a function gains → Evaluation (metrics + cost + the error signal of the primary
// coordinate). evaluateGains() is the evaluator of the closed loop on the simulated robot
// (loop::ClosedLoop on a loop::SimBackend, default integrator, zero-order hold): on the torque path
// τ_a is applied as a generalised force, on the stack path the whole control stack runs (IMU and
// encoder models → estimator → controller → allocation → quantised, limited currents → motors), as
// `softshape simulate --path torque|stack` does; the tests supply their own evaluators for plants
// with a known critical gain.
//
// Cost (lower is better), the thesis's priorities (§IV "primary focus lies on optimizing
// steady-state error ... minimizing settling time ... prevent excessive overshooting"), plus the
// actuator: on the stack path the XH430-W350's limits (docs/actuators.md) bind at high gains, and a
// tuning that leans on them is one the rig cannot follow:
//   J = w_ss |e_ss %| + w_ts t_s [s] + w_os overshoot % + w_sat saturated %
//       + unsettled_penalty (t_s := duration)  when the response does not settle,
//       + violation_penalty + violation_slope · (overshoot % − overshoot_bound)
//                                              when overshoot % > overshoot_bound,
//       + violation_penalty + violation_slope · (saturated % − saturation_bound)
//                                              when saturated % > saturation_bound,
//   J = failure_penalty                        when the run fails (integrator failure, non-finite
//                                              state, unusable controller output).
// "saturated %" is Evaluation::saturatedPercent(): the share of the run's control intervals in
// which an actuator limit bound, in % — the largest of the three kinds loop::SimBackend counts
// (goal current at ±Current Limit, tension capped at the stall torque, torque–speed line lowering a
// tension); 0 on the torque path, which has no motor. The two bounds are constraints: with the
// default weights an ok run within both costs less than violation_penalty unless its
// |e_ss| exceeds about 220 % (4·|e_ss| + 5 + 2.5 + 2 + 100 < 1000), and any run outside one costs
// more, so the optimiser prefers every feasible point to every infeasible one;
// satisfiesConstraints() is the check.

#include <functional>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/experiment/metrics.hpp"
#include "softshape/loop/backend.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sim/plant.hpp"

namespace softshape::ident {

/// Scalar gains broadcast to every actuated coordinate [N·m/rad · (1, s, 1/s)].
struct Gains {
  double kp{1.0};
  double kd{0.0};
  double ki{0.0};
};

/// "kp=…,kd=…[,ki=…]" (ki only when `with_integral`), %.6g.
[[nodiscard]] std::string formatGains(const Gains& gains, bool with_integral);

/// Weights and constraints of the tuning cost (see the header comment).
struct CostWeights {
  double steady_state_error{4.0};  ///< per % of |e_ss|
  double settling_time{1.0};       ///< per s
  double overshoot{0.5};           ///< per %
  double saturation{1.0};          ///< per % of the control intervals with a limit bound
  double unsettled_penalty{100.0};
  double failure_penalty{1.0e4};
  /// Constraint: overshoot ≤ this [% of the step].
  double overshoot_bound{5.0};
  /// Constraint: saturated share ≤ this [% of the control intervals]; 2 % is 10 ticks of a 5 s
  /// run at 100 Hz (the thesis's Table IV gains on SV1 bind in 0–7 of 500).
  double saturation_bound{2.0};
  double violation_penalty{1000.0};  ///< added once per violated bound
  double violation_slope{10.0};      ///< per % beyond a bound
};

/// Result of one closed-loop evaluation.
struct Evaluation {
  Gains gains;
  bool ok{false};  ///< the run completed and the metrics exist
  /// The run diverged (|Δ| > 3 rad or |δL| > 50 mm on the shortest segment, see evaluateGains),
  /// the state became non-finite, the integrator failed or the controller output was unusable:
  /// beyond the stability limit.
  bool unstable{false};
  std::string failure;  ///< why not ok
  /// Worst case over the coordinates with a non-zero step (experiment::combineWorst).
  experiment::StepMetrics metrics;
  double cost{0.0};
  /// Sample times [s] and normalised error (r − y)/|r − y0| of the primary coordinate (the one
  /// with the largest normalised step), for the oscillation test.
  std::vector<double> times;
  std::vector<double> error;
  /// Control intervals of the run [ticks] and those in which an actuator limit bound, per kind
  /// (loop::SimBackend::saturation(); all zero on the torque path). Filled whenever the loop ran.
  long ticks{0};
  sim::SaturationCounts saturation;
  /// 100 · max(current, tension, speed) / ticks [% of the control intervals]; 0 without ticks.
  [[nodiscard]] double saturatedPercent() const noexcept;
};

/// The cost of `evaluation` (uses ok, metrics, ticks, saturation); `duration` [s] replaces t_s
/// when not settled.
[[nodiscard]] double tuningCost(const Evaluation& evaluation,
                                const CostWeights& weights,
                                double duration);
/// The run is ok, its overshoot ≤ overshoot_bound and its saturated share ≤ saturation_bound.
[[nodiscard]] bool satisfiesConstraints(const Evaluation& evaluation, const CostWeights& weights);
/// Why `evaluation` is outside the constraints ("overshoot 7.2 % > 5 %; saturated 3.4 % of the
/// control intervals > 2 % (current 0, tension 0, speed 17 of 500)"); empty when it is within.
[[nodiscard]] std::string constraintViolations(const Evaluation& evaluation,
                                               const CostWeights& weights);

using Evaluator = std::function<Evaluation(const Gains&)>;

/// One closed-loop tuning problem on the simulated robot.
struct TuningProblem {
  const Model* controller_model{nullptr};  ///< the controller's model (required)
  const Model* plant_model{nullptr};       ///< the simulated robot; nullptr = controller_model
  control::ControlLaw law{control::ControlLaw::kPidPlus};
  control::ControllerConfig base;  ///< options besides the gains (deadband, anti-windup, p, …)
  /// The reference (built on controller_model); its first target is the analysed step from q = 0.
  const control::SetpointReference* reference{nullptr};
  double duration{5.0};         ///< [s]
  double control_period{0.01};  ///< zero-order hold [s]
  /// kStack (default): sensors → ControlStack → currents → motor model, with the actuator limits
  /// (tension bounds, motor current limit and quantisation, and `plant`'s stall cap and
  /// torque–speed line), the rig's path; kTorque: ideal generalised force, no actuator limits. The
  /// response analysed is the true state (the log's q_ columns) on both paths.
  loop::ControlPath path{loop::ControlPath::kStack};
  /// The simulated motors (stack path): the real XH430 by default (stall cap, torque–speed line);
  /// both limits off is the ideal actuator (docs/actuators.md).
  sim::PlantOptions plant{};
  CostWeights weights;
  /// Metric options for the angle coordinates; band_floor / zero_step_threshold are replaced by
  /// 1e-4 rad and 1e-5 m as in `softshape simulate`.
  experiment::StepResponseOptions metric_options;
};

/// Closed loop from rest at q = 0 to reference->full(0) with `gains` (ki ignored for laws without
/// integral; for integral laws ki ≤ 0 is replaced by 1e-12, "integral off"). Errors (bad problem or
/// invalid gains) are returned as Evaluation{ok = false, cost = failure_penalty}.
[[nodiscard]] Evaluation evaluateGains(const TuningProblem& problem, const Gains& gains);
/// The problem as an Evaluator (captures `problem` by reference: it must outlive the evaluator).
[[nodiscard]] Evaluator makeEvaluator(const TuningProblem& problem);

/// Sustained-oscillation test on a normalised error signal.
struct OscillationOptions {
  double window_fraction{0.5};      ///< analyse the last fraction of the record
  int min_crossings{4};             ///< sign changes of e − mean(e) in the window
  double min_amplitude{2e-3};       ///< of e − mean(e) in the window (fraction of the step)
  double min_amplitude_ratio{0.8};  ///< amplitude(second half) / amplitude(first half) ≥ this
};

/// True when the last part of (times, error) oscillates with non-decaying amplitude.
[[nodiscard]] bool hasSustainedOscillation(const std::vector<double>& times,
                                           const std::vector<double>& error,
                                           const OscillationOptions& options = {});

/// Settings of Algorithm 1.
struct Algorithm1Options {
  Gains initial{0.5, 0.0, 0.0};  ///< K_P start, K_D start (0 → kd_start), K_I start (0 → ki_start)
  bool has_integral{true};       ///< tune K_I (stage 3)
  double kp_growth{1.5};         ///< geometric step of K_P in stage 1
  int kp_refinements{5};  ///< bisections (geometric) between last stable and first oscillating
  int max_kp_steps{40};
  double kd_start{0.01};
  double kd_growth{1.5};
  int max_kd_steps{40};
  double ki_start{0.1};
  double ki_growth{1.5};
  int max_ki_steps{40};
  double critical_fraction{0.6};        ///< K_P = 0.6 K_u
  double backoff{0.8};                  ///< K ← 0.8 K when overdamped / overshooting
  double overshoot_threshold{1.0};      ///< "no overshoot": ≤ this [%]
  double steady_state_tolerance{0.05};  ///< |e_ss| ≤ this [%] counts as zero
  OscillationOptions oscillation;
};

enum class TuningStage { kCriticalGain, kRefineCritical, kDerivative, kIntegral, kFinal };
[[nodiscard]] const char* toString(TuningStage stage) noexcept;

/// One evaluated step of a tuning procedure.
struct TraceStep {
  TuningStage stage{TuningStage::kCriticalGain};
  Gains gains;
  double cost{0.0};
  bool ok{false};
  bool oscillating{false};
  double steady_state_error{0.0};  ///< [%]
  double settling_time{0.0};       ///< [s], +inf if not settled
  double overshoot{0.0};           ///< [%]
  double saturated{0.0};           ///< Evaluation::saturatedPercent() [% of the control intervals]
  std::string note;
};

struct TuningResult {
  Gains gains;
  Evaluation evaluation;      ///< of `gains`
  double critical_gain{0.0};  ///< K_u (Algorithm 1)
  std::vector<TraceStep> trace;
  int evaluations{0};
};

/// Thesis Algorithm 1: (1) K_P ← K_P·growth (K_D, K_I at their initial values, K_I "off") until
/// sustained oscillation or instability, refined by geometric bisection → K_u; (2) K_P = 0.6 K_u,
/// K_D ← K_D·growth until the overshoot ≤ threshold (critically damped), then K_D ← 0.8 K_D while
/// that keeps the overshoot ≤ threshold and shortens the settling time (the overdamped back-off);
/// when the sampled loop turns unstable before it is critically damped, the K_D with the least
/// overshoot is kept; (3) K_I ← K_I·growth while |e_ss| decreases and exceeds the tolerance; when
/// overshoot appears (beyond the threshold and beyond stage 2's overshoot) K_I ← 0.8 K_I until it
/// is gone. Fails when no oscillation is found within max_kp_steps or no K_D gives a usable run.
[[nodiscard]] Expected<TuningResult> runAlgorithm1(const Evaluator& evaluate,
                                                   const Algorithm1Options& options = {});

/// Settings of backOffToConstraints().
struct ConstraintBackoffOptions {
  double factor{0.8};  ///< K_P, K_D, K_I ← factor · (K_P, K_D, K_I) per step (the thesis's 0.8)
  int max_steps{30};   ///< 0.8^30 ≈ 1e-3
};

/// When `start` is outside the constraints of `weights` (satisfiesConstraints), backs its gains off
/// step by step until a run is within them (at most max_steps evaluations, each added to the trace
/// as stage kFinal): while the saturated share is beyond its bound (or the run failed) all gains
/// are scaled by options.factor (less current, slower tendon retraction); while only the overshoot
/// is beyond its bound, K_I ← factor · K_I and K_D ← K_D / factor (Algorithm 1's overshoot
/// remedies, K_P kept). Returns `start` unchanged when it is within the constraints already, and
/// the last run when none is (the caller checks satisfiesConstraints). It gives the optimiser a
/// feasible start.
[[nodiscard]] Expected<TuningResult> backOffToConstraints(
    const Evaluator& evaluate,
    const TuningResult& start,
    const CostWeights& weights,
    const ConstraintBackoffOptions& options = {});

enum class OptimizerAlgorithm { kNelderMead, kSubplex, kBobyqa };
/// "neldermead", "subplex", "bobyqa".
[[nodiscard]] Expected<OptimizerAlgorithm> parseOptimizerAlgorithm(const std::string& name);

struct OptimizerOptions {
  OptimizerAlgorithm algorithm{OptimizerAlgorithm::kNelderMead};
  bool has_integral{true};  ///< optimise log K_I too
  int max_evaluations{80};
  double bound_factor{10.0};        ///< each gain stays in [start / f, start · f]
  double initial_step{0.3};         ///< initial simplex / trust-region step in log-gain
  double relative_tolerance{1e-3};  ///< on the cost
};

/// Minimises the evaluator's cost over log-gains (bounded, started from `start`) with NLopt. The
/// start is evaluated first, so the result's cost is never above the start's. The trace holds every
/// evaluation that improved on the best so far (stage kFinal).
[[nodiscard]] Expected<TuningResult> optimizeGains(const Evaluator& evaluate,
                                                   const Gains& start,
                                                   const OptimizerOptions& options = {});

}  // namespace softshape::ident
