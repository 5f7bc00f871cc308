#include "softshape/ident/tuning.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <nlopt.hpp>

#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/runlog/columns.hpp"

namespace softshape::ident {
namespace {

constexpr double kIntegralOff = 1e-12;          // "K_I = 0" for laws whose K_I must be > 0
constexpr double kAngleDivergence = 3.0;        // [rad]
constexpr double kElongationDivergence = 0.05;  // [m]

double unitScale(const Model& model, int k) {
  return !model.isAngle(k) ? 0.01 : 1.0;
}

Evaluation failed(Evaluation ev, const CostWeights& weights, std::string why, bool unstable) {
  ev.ok = false;
  ev.unstable = unstable;
  ev.failure = std::move(why);
  ev.cost = weights.failure_penalty;
  return ev;
}

TraceStep traceOf(TuningStage stage, const Evaluation& ev, bool oscillating, std::string note) {
  TraceStep s;
  s.stage = stage;
  s.gains = ev.gains;
  s.cost = ev.cost;
  s.ok = ev.ok;
  s.oscillating = oscillating;
  s.steady_state_error = ev.ok ? ev.metrics.steady_state_error : 0.0;
  s.settling_time = ev.ok && ev.metrics.settled ? ev.metrics.settling_time
                                                : std::numeric_limits<double>::infinity();
  s.overshoot = ev.ok ? ev.metrics.overshoot : 0.0;
  s.saturated = ev.saturatedPercent();
  s.note = ev.ok ? std::move(note) : (note.empty() ? ev.failure : note + ": " + ev.failure);
  return s;
}

double settlingOrInf(const Evaluation& ev) {
  return ev.ok && ev.metrics.settled ? ev.metrics.settling_time
                                     : std::numeric_limits<double>::infinity();
}

}  // namespace

std::string formatGains(const Gains& gains, bool with_integral) {
  if (with_integral)
    return fmt::format("kp={:.6g},kd={:.6g},ki={:.6g}", gains.kp, gains.kd, gains.ki);
  return fmt::format("kp={:.6g},kd={:.6g}", gains.kp, gains.kd);
}

double Evaluation::saturatedPercent() const noexcept {
  if (ticks <= 0) return 0.0;
  const long worst = std::max({saturation.current, saturation.tension, saturation.speed});
  return 100.0 * static_cast<double>(worst) / static_cast<double>(ticks);
}

double tuningCost(const Evaluation& evaluation, const CostWeights& weights, double duration) {
  if (!evaluation.ok) return weights.failure_penalty;
  const auto& m = evaluation.metrics;
  const double ts = m.settled ? m.settling_time : duration;
  const double saturated = evaluation.saturatedPercent();
  double cost = weights.steady_state_error * std::abs(m.steady_state_error) +
                weights.settling_time * ts + weights.overshoot * m.overshoot +
                weights.saturation * saturated;
  if (!m.settled) cost += weights.unsettled_penalty;
  if (m.overshoot > weights.overshoot_bound)
    cost += weights.violation_penalty +
            weights.violation_slope * (m.overshoot - weights.overshoot_bound);
  if (saturated > weights.saturation_bound)
    cost += weights.violation_penalty +
            weights.violation_slope * (saturated - weights.saturation_bound);
  return std::isfinite(cost) ? cost : weights.failure_penalty;
}

bool satisfiesConstraints(const Evaluation& evaluation, const CostWeights& weights) {
  return evaluation.ok && evaluation.metrics.overshoot <= weights.overshoot_bound &&
         evaluation.saturatedPercent() <= weights.saturation_bound;
}

std::string constraintViolations(const Evaluation& evaluation, const CostWeights& weights) {
  if (!evaluation.ok) return "run failed: " + evaluation.failure;
  std::string out;
  if (evaluation.metrics.overshoot > weights.overshoot_bound)
    out = fmt::format(
        "overshoot {:.4g} % > {:.4g} %", evaluation.metrics.overshoot, weights.overshoot_bound);
  const double saturated = evaluation.saturatedPercent();
  if (saturated > weights.saturation_bound) {
    if (!out.empty()) out += "; ";
    out += fmt::format(
        "saturated {:.4g} % of the control intervals > {:.4g} % (current {}, tension {}, speed {} "
        "of {})",
        saturated,
        weights.saturation_bound,
        evaluation.saturation.current,
        evaluation.saturation.tension,
        evaluation.saturation.speed,
        evaluation.ticks);
  }
  return out;
}

Evaluation evaluateGains(const TuningProblem& problem, const Gains& gains) {
  Evaluation ev;
  ev.gains = gains;
  const CostWeights& w = problem.weights;
  if (problem.controller_model == nullptr || problem.reference == nullptr)
    return failed(
        std::move(ev), w, "tuning problem: controller_model and reference are required", false);
  if (!(problem.duration > 0.0) || !(problem.control_period > 0.0) ||
      problem.control_period > problem.duration)
    return failed(std::move(ev),
                  w,
                  fmt::format("tuning problem: duration {} s / control_period {} s: expected "
                              "0 < period <= duration",
                              problem.duration,
                              problem.control_period),
                  false);
  const Model& cm = *problem.controller_model;
  const Model& pm = problem.plant_model != nullptr ? *problem.plant_model : cm;
  if (pm.nq != cm.nq)
    return failed(
        std::move(ev), w, "tuning problem: plant and controller models differ in nq", false);

  control::ControllerConfig config = problem.base;
  config.law = problem.law;
  config.kp = VectorX::Constant(1, gains.kp);
  config.kd = VectorX::Constant(1, gains.kd);
  config.ki = VectorX::Constant(1, gains.ki > 0.0 ? gains.ki : kIntegralOff);
  auto params = control::makeControllerParams(cm, config);
  if (!params) return failed(std::move(ev), w, params.error().message, false);

  const int nq = cm.nq;
  const VectorX& q_bar = problem.reference->full(0);
  // The one closed loop on the simulated robot. The tuner's divergence bounds: 3 rad on the
  // angles, 50 mm on the elongations. The loop bounds δL by a fraction of each segment's rest
  // length; the fraction is chosen so that the shortest segment keeps the 50 mm bound (longer
  // segments get a proportionally larger one) — equal for the single-segment and
  // equal-length robots.
  double shortest_rest_length = std::numeric_limits<double>::infinity();
  for (const SegmentModel& seg : cm.segments)
    shortest_rest_length = std::min(shortest_rest_length, seg.rest_length);
  loop::LoopOptions loop_options;
  loop_options.path = problem.path;
  loop_options.period = problem.control_period;
  loop_options.duration = problem.duration;
  loop_options.divergence_angle = kAngleDivergence;
  loop_options.divergence_elongation_fraction =
      std::isfinite(shortest_rest_length) && shortest_rest_length > 0.0
          ? kElongationDivergence / shortest_rest_length
          : loop::LoopOptions{}.divergence_elongation_fraction;
  auto closed_loop = loop::ClosedLoop::create(cm, *params, *problem.reference, loop_options);
  if (!closed_loop) return failed(std::move(ev), w, closed_loop.error().message, false);
  loop::SimBackendOptions backend_options;
  backend_options.imu.rate = 1.0 / problem.control_period;  // one fused sample per tick
  backend_options.plant = problem.plant;
  auto backend = loop::SimBackend::create(pm, backend_options);
  if (!backend)
    return failed(std::move(ev), w, "simulated robot: " + backend.error().message, false);
  const loop::LoopResult result = closed_loop->run(**backend);
  ev.ticks = static_cast<long>(result.ticks);
  if (problem.path == loop::ControlPath::kStack) ev.saturation = (*backend)->saturation();
  if (result.status == loop::LoopStatus::kBackendFailure && result.ticks == 0)
    return failed(std::move(ev), w, result.message, false);  // set-up (e.g. no motors), not a run

  const runlog::Table& log = closed_loop->log();
  auto layout = runlog::standardLayout(cm);
  if (!layout) return failed(std::move(ev), w, layout.error().message, false);
  const auto column_q = [&layout](int k) { return layout->q[static_cast<std::size_t>(k)]; };
  std::vector<double> times(static_cast<std::size_t>(log.rows));
  for (int r = 0; r < log.rows; ++r) times[static_cast<std::size_t>(r)] = log.at(r, layout->t);

  // Primary coordinate: the largest step in unit-scaled terms (1 rad ~ 10 mm).
  int primary = -1;
  double best_step = 0.0;
  std::vector<int> stepped;
  for (int k = 0; k < nq; ++k) {
    const double threshold = !cm.isAngle(k) ? 1e-5 : 1e-4;
    if (std::abs(q_bar[k]) <= threshold) continue;
    stepped.push_back(k);
    const double scaled = std::abs(q_bar[k]) / unitScale(cm, k);
    if (scaled > best_step) {
      best_step = scaled;
      primary = k;
    }
  }
  if (primary >= 0) {
    ev.times = times;
    ev.error.resize(times.size());
    for (int r = 0; r < log.rows; ++r)
      ev.error[static_cast<std::size_t>(r)] =
          (q_bar[primary] - log.at(r, column_q(primary))) / std::abs(q_bar[primary]);
  }
  if (result.status == loop::LoopStatus::kDiverged)
    return failed(std::move(ev), w, fmt::format("diverged at t = {:.3f} s", result.end_time), true);
  if (result.status == loop::LoopStatus::kBackendFailure)
    return failed(std::move(ev),
                  w,
                  result.message.empty()
                      ? fmt::format("integrator failure at t = {:.3f} s", result.end_time)
                      : result.message,
                  true);
  if (result.unusable_ticks > 0)
    return failed(std::move(ev), w, "unusable controller output", true);
  if (primary < 0) return failed(std::move(ev), w, "the reference is a zero-size step", false);
  if (log.rows < 3) return failed(std::move(ev), w, "too few samples", false);

  std::vector<experiment::StepMetrics> per_coordinate;
  std::vector<double> values(static_cast<std::size_t>(log.rows));
  for (int k : stepped) {
    for (int r = 0; r < log.rows; ++r) values[static_cast<std::size_t>(r)] = log.at(r, column_q(k));
    experiment::StepResponseOptions opt = problem.metric_options;
    opt.band_floor = !cm.isAngle(k) ? 1e-5 : 1e-4;
    opt.zero_step_threshold = opt.band_floor;
    auto m = experiment::computeStepMetrics(times, values, {0.0, q_bar[k], 0.0}, opt);
    if (!m) return failed(std::move(ev), w, m.error().message, false);
    per_coordinate.push_back(*m);
  }
  auto worst = experiment::combineWorst(per_coordinate);
  if (!worst) return failed(std::move(ev), w, worst.error().message, false);
  ev.metrics = *worst;
  ev.ok = true;
  ev.cost = tuningCost(ev, w, problem.duration);
  return ev;
}

Evaluator makeEvaluator(const TuningProblem& problem) {
  return [&problem](const Gains& g) { return evaluateGains(problem, g); };
}

bool hasSustainedOscillation(const std::vector<double>& times,
                             const std::vector<double>& error,
                             const OscillationOptions& options) {
  const std::size_t n = std::min(times.size(), error.size());
  if (n < 8) return false;
  const double t_end = times[n - 1];
  const double t_start = t_end - options.window_fraction * (t_end - times[0]);
  std::size_t first = 0;
  while (first < n && times[first] < t_start) ++first;
  if (n - first < 8) return false;
  double mean = 0.0;
  for (std::size_t i = first; i < n; ++i) mean += error[i];
  mean /= static_cast<double>(n - first);
  const std::size_t mid = first + (n - first) / 2;
  double amp_first = 0.0;
  double amp_second = 0.0;
  int crossings = 0;
  int last_sign = 0;
  for (std::size_t i = first; i < n; ++i) {
    const double d = error[i] - mean;
    if (!std::isfinite(d)) return true;  // a non-finite error is an unstable loop
    (i < mid ? amp_first : amp_second) = std::max(i < mid ? amp_first : amp_second, std::abs(d));
    const int sign = d > 0.0 ? 1 : (d < 0.0 ? -1 : 0);
    if (sign != 0) {
      if (last_sign != 0 && sign != last_sign) ++crossings;
      last_sign = sign;
    }
  }
  const double amplitude = std::max(amp_first, amp_second);
  if (amplitude < options.min_amplitude || crossings < options.min_crossings) return false;
  return amp_second >= options.min_amplitude_ratio * amp_first;
}

const char* toString(TuningStage stage) noexcept {
  switch (stage) {
    case TuningStage::kCriticalGain:
      return "critical-gain";
    case TuningStage::kRefineCritical:
      return "refine-critical";
    case TuningStage::kDerivative:
      return "derivative";
    case TuningStage::kIntegral:
      return "integral";
    case TuningStage::kFinal:
      return "final";
  }
  return "?";
}

Expected<TuningResult> runAlgorithm1(const Evaluator& evaluate, const Algorithm1Options& o) {
  if (!evaluate) return Error{"runAlgorithm1: no evaluator"};
  if (!(o.initial.kp > 0.0) || !(o.kp_growth > 1.0) || !(o.kd_growth > 1.0) ||
      !(o.ki_growth > 1.0) || !(o.backoff > 0.0 && o.backoff < 1.0) ||
      !(o.critical_fraction > 0.0 && o.critical_fraction < 1.0) || o.initial.kd < 0.0 ||
      !(o.kd_start > 0.0) || !(o.ki_start > 0.0))
    return Error{fmt::format(
        "runAlgorithm1: options: initial kp {} (expected > 0), growth factors {}/{}/{} (> 1), "
        "backoff {} and critical_fraction {} (in (0, 1)), kd_start {} and ki_start {} (> 0)",
        o.initial.kp,
        o.kp_growth,
        o.kd_growth,
        o.ki_growth,
        o.backoff,
        o.critical_fraction,
        o.kd_start,
        o.ki_start)};
  TuningResult result;
  auto run = [&](const Gains& g) {
    ++result.evaluations;
    return evaluate(g);
  };
  auto oscillates = [&](const Evaluation& ev) {
    return ev.unstable || hasSustainedOscillation(ev.times, ev.error, o.oscillation);
  };

  // Stage 1: critical gain with K_D at its initial value and the integral off.
  const double kd0 = o.initial.kd;
  double kp = o.initial.kp;
  double kp_stable = 0.0;
  double kp_critical = 0.0;
  for (int i = 0; i < o.max_kp_steps; ++i) {
    const Evaluation ev = run({kp, kd0, 0.0});
    const bool osc = oscillates(ev);
    result.trace.push_back(
        traceOf(TuningStage::kCriticalGain, ev, osc, osc ? "sustained oscillation" : ""));
    if (osc) {
      kp_critical = kp;
      break;
    }
    kp_stable = kp;
    kp *= o.kp_growth;
  }
  if (kp_critical <= 0.0)
    return Error{
        fmt::format("runAlgorithm1: no sustained oscillation up to K_P = {:.6g} ({} steps)",
                    kp / o.kp_growth,
                    o.max_kp_steps)};
  if (kp_stable > 0.0) {
    for (int i = 0; i < o.kp_refinements; ++i) {
      const double mid = std::sqrt(kp_stable * kp_critical);
      const Evaluation ev = run({mid, kd0, 0.0});
      const bool osc = oscillates(ev);
      result.trace.push_back(
          traceOf(TuningStage::kRefineCritical, ev, osc, osc ? "sustained oscillation" : ""));
      (osc ? kp_critical : kp_stable) = mid;
    }
  }
  result.critical_gain = kp_critical;
  kp = o.critical_fraction * kp_critical;

  // Stage 2: K_D up to critical damping, back-off while overdamped.
  double kd = kd0 > 0.0 ? kd0 : o.kd_start;
  Evaluation current = run({kp, kd, 0.0});
  bool damped = false;
  Evaluation least;  // least overshoot seen (for loops that cannot be critically damped)
  for (int i = 0; i < o.max_kd_steps; ++i) {
    if (!current.ok) {
      // More derivative action destabilises the sampled loop before it is critically damped.
      result.trace.push_back(
          traceOf(TuningStage::kDerivative, current, false, "unstable: K_D limit reached"));
      break;
    }
    if (current.metrics.overshoot <= o.overshoot_threshold) {
      result.trace.push_back(
          traceOf(TuningStage::kDerivative, current, false, "critically damped"));
      damped = true;
      break;
    }
    result.trace.push_back(traceOf(TuningStage::kDerivative, current, false, "overshoot"));
    if (!least.ok || current.metrics.overshoot < least.metrics.overshoot) least = current;
    kd *= o.kd_growth;
    current = run({kp, kd, 0.0});
  }
  if (!damped) {
    if (!least.ok)
      return Error{
          fmt::format("runAlgorithm1: no usable K_D at K_P = {:.6g}: {}", kp, current.failure)};
    current = least;
    kd = least.gains.kd;
    result.trace.push_back(traceOf(
        TuningStage::kDerivative, current, false, "not critically damped: least overshoot kept"));
  }
  if (damped) {
    for (int i = 0; i < o.max_kd_steps; ++i) {
      const Evaluation cand = run({kp, kd * o.backoff, 0.0});
      const bool better = cand.ok && cand.metrics.overshoot <= o.overshoot_threshold &&
                          settlingOrInf(cand) < settlingOrInf(current);
      result.trace.push_back(
          traceOf(TuningStage::kDerivative,
                  cand,
                  false,
                  better ? "overdamped: back-off 0.8 accepted" : "back-off 0.8 rejected"));
      if (!better) break;
      kd *= o.backoff;
      current = cand;
    }
  }
  if (!current.ok)
    return Error{
        fmt::format("runAlgorithm1: no usable K_D at K_P = {:.6g}: {}", kp, current.failure)};

  // Stage 3: K_I while the steady-state error decreases, back-off on overshoot.
  double ki = 0.0;
  if (o.has_integral) {
    double trial = o.initial.ki > 0.0 ? o.initial.ki : o.ki_start;
    double best_abs_ss = std::abs(current.metrics.steady_state_error);
    // "Overshoot observed": beyond the threshold and beyond what K_P, K_D alone leave.
    const double overshoot_limit =
        std::max(o.overshoot_threshold, current.metrics.overshoot + o.overshoot_threshold);
    for (int i = 0; i < o.max_ki_steps; ++i) {
      Evaluation ev = run({kp, kd, trial});
      if (!ev.ok || ev.metrics.overshoot > overshoot_limit) {
        result.trace.push_back(
            traceOf(TuningStage::kIntegral, ev, false, "overshoot: back-off 0.8"));
        bool fixed = false;
        for (int j = 0; j < o.max_ki_steps && trial * o.backoff > ki; ++j) {
          trial *= o.backoff;
          ev = run({kp, kd, trial});
          const bool good = ev.ok && ev.metrics.overshoot <= overshoot_limit;
          result.trace.push_back(traceOf(TuningStage::kIntegral,
                                         ev,
                                         false,
                                         good ? "overshoot gone" : "overshoot: back-off 0.8"));
          if (good) {
            fixed = true;
            break;
          }
        }
        if (fixed && (ki == 0.0 || ev.cost <= current.cost)) {
          ki = trial;
          current = ev;
        }
        break;
      }
      const double abs_ss = std::abs(ev.metrics.steady_state_error);
      const bool improved = abs_ss < best_abs_ss || ki == 0.0;
      result.trace.push_back(traceOf(TuningStage::kIntegral,
                                     ev,
                                     false,
                                     improved ? "steady-state error reduced" : "no improvement"));
      if (!improved) break;
      ki = trial;
      current = ev;
      best_abs_ss = abs_ss;
      if (abs_ss <= o.steady_state_tolerance) break;
      trial *= o.ki_growth;
    }
    if (ki == 0.0) ki = kIntegralOff;
  }
  result.gains = {kp, kd, o.has_integral ? ki : 0.0};
  result.evaluation = current;
  result.trace.push_back(traceOf(TuningStage::kFinal, current, false, "Algorithm 1 result"));
  return result;
}

Expected<TuningResult> backOffToConstraints(const Evaluator& evaluate,
                                            const TuningResult& start,
                                            const CostWeights& weights,
                                            const ConstraintBackoffOptions& o) {
  if (!evaluate) return Error{"backOffToConstraints: no evaluator"};
  if (!(o.factor > 0.0 && o.factor < 1.0) || o.max_steps < 0)
    return Error{fmt::format(
        "backOffToConstraints: factor {} (expected in (0, 1)), max_steps {} (expected >= 0)",
        o.factor,
        o.max_steps)};
  TuningResult result = start;
  Gains gains = start.gains;
  for (int i = 0; i < o.max_steps && !satisfiesConstraints(result.evaluation, weights); ++i) {
    const Evaluation& last = result.evaluation;
    if (!last.ok || last.saturatedPercent() > weights.saturation_bound)
      gains = {o.factor * gains.kp, o.factor * gains.kd, o.factor * gains.ki};
    else  // overshoot alone: less integral action, more damping
      gains = {gains.kp, gains.kd / o.factor, o.factor * gains.ki};
    ++result.evaluations;
    Evaluation ev = evaluate(gains);
    const bool within = satisfiesConstraints(ev, weights);
    result.trace.push_back(traceOf(TuningStage::kFinal,
                                   ev,
                                   false,
                                   within ? "constraint back-off: within the constraints"
                                   : ev.ok
                                       ? "constraint back-off: " + constraintViolations(ev, weights)
                                       : "constraint back-off"));
    result.gains = gains;
    result.evaluation = std::move(ev);
  }
  return result;
}

Expected<OptimizerAlgorithm> parseOptimizerAlgorithm(const std::string& name) {
  if (name == "neldermead") return OptimizerAlgorithm::kNelderMead;
  if (name == "subplex") return OptimizerAlgorithm::kSubplex;
  if (name == "bobyqa") return OptimizerAlgorithm::kBobyqa;
  return Error{"optimizer '" + name + "': expected neldermead, subplex or bobyqa"};
}

namespace {

struct ObjectiveContext {
  const Evaluator* evaluate;
  bool has_integral;
  TuningResult* result;
  bool have_best{false};
};

Gains gainsFromLog(const std::vector<double>& x, bool has_integral) {
  return {std::exp(x[0]), std::exp(x[1]), has_integral ? std::exp(x[2]) : 0.0};
}

double objective(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  auto* ctx = static_cast<ObjectiveContext*>(data);
  const Gains g = gainsFromLog(x, ctx->has_integral);
  ++ctx->result->evaluations;
  Evaluation ev = (*ctx->evaluate)(g);
  if (!ctx->have_best || ev.cost < ctx->result->evaluation.cost) {
    ctx->result->trace.push_back(traceOf(TuningStage::kFinal, ev, false, "improved"));
    ctx->result->gains = g;
    ctx->result->evaluation = std::move(ev);
    ctx->have_best = true;
    return ctx->result->evaluation.cost;
  }
  return ev.cost;
}

}  // namespace

Expected<TuningResult> optimizeGains(const Evaluator& evaluate,
                                     const Gains& start,
                                     const OptimizerOptions& o) {
  if (!evaluate) return Error{"optimizeGains: no evaluator"};
  if (!(start.kp > 0.0) || !(start.kd > 0.0) || (o.has_integral && !(start.ki > 0.0)))
    return Error{fmt::format("optimizeGains: start {}: expected every optimised gain > 0",
                             formatGains(start, o.has_integral))};
  if (!(o.bound_factor > 1.0) || o.max_evaluations < 1 || !(o.initial_step > 0.0))
    return Error{fmt::format(
        "optimizeGains: bound_factor {} (expected > 1), max_evaluations {} (>= 1), initial_step {} "
        "(> 0)",
        o.bound_factor,
        o.max_evaluations,
        o.initial_step)};
  const unsigned n = o.has_integral ? 3U : 2U;
  std::vector<double> x{std::log(start.kp), std::log(start.kd)};
  if (o.has_integral) x.push_back(std::log(start.ki));
  const double span = std::log(o.bound_factor);
  std::vector<double> lower(n), upper(n);
  for (unsigned i = 0; i < n; ++i) {
    lower[i] = x[i] - span;
    upper[i] = x[i] + span;
  }
  nlopt::algorithm algorithm = nlopt::LN_NELDERMEAD;
  if (o.algorithm == OptimizerAlgorithm::kSubplex) algorithm = nlopt::LN_SBPLX;
  if (o.algorithm == OptimizerAlgorithm::kBobyqa) algorithm = nlopt::LN_BOBYQA;

  TuningResult result;
  ObjectiveContext ctx{&evaluate, o.has_integral, &result};
  std::vector<double> unused;
  (void)objective(x, unused, &ctx);  // the start: the result never does worse
  if (o.max_evaluations > 1) {
    nlopt::opt opt(algorithm, n);
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_min_objective(objective, &ctx);
    opt.set_initial_step(o.initial_step);
    opt.set_maxeval(o.max_evaluations - 1);
    opt.set_ftol_rel(o.relative_tolerance);
    double best = 0.0;
    try {
      (void)opt.optimize(x, best);
    } catch (const std::exception&) {
      // roundoff_limited / forced_stop etc.: the best point seen so far is kept in `result`.
    }
  }
  return result;
}

}  // namespace softshape::ident
