// Tuning: the oscillation test, the cost, Algorithm 1's critical gain on a spring–mass plant whose
// 100 Hz sampled-loop critical gain is computed here from the closed-loop discrete eigenvalues,
// and Algorithm 1 + NLopt on the simulated SV1 with PID+.
#include "softshape/ident/tuning.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <numbers>

#include "softshape/control/reference.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::ident {
namespace {

// ---------------------------------------------------------------------------------------------
// Spring–mass m ẍ + d ẋ + k x = u with u held over each period T (exact discretisation).
struct SpringMass {
  double m{0.005}, d{0.05}, k{3.0}, period{0.01};
  Eigen::Matrix2d phi;
  Eigen::Vector2d gamma;

  SpringMass() { discretise(); }
  void discretise() {
    // Φ = exp(A T), Γ = ∫ exp(A s) ds B from the augmented 3×3 exponential by scaling and
    // squaring of a 20-term Taylor series (exact to round-off for this size).
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    a(0, 1) = 1.0;
    a(1, 0) = -k / m;
    a(1, 1) = -d / m;
    a(1, 2) = 1.0 / m;
    const int squarings = 12;
    const Eigen::Matrix3d x = a * (period / std::pow(2.0, squarings));
    Eigen::Matrix3d e = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d term = Eigen::Matrix3d::Identity();
    for (int i = 1; i <= 20; ++i) {
      term = term * x / static_cast<double>(i);
      e += term;
    }
    for (int i = 0; i < squarings; ++i) e = e * e;
    phi = e.topLeftCorner<2, 2>();
    gamma = e.topRightCorner<2, 1>();
  }
  /// Spectral radius of the sampled P loop u_k = kp (r − x_k).
  [[nodiscard]] double spectralRadius(double kp) const {
    Eigen::Matrix2d cl = phi;
    cl.col(0) -= gamma * kp;
    return cl.eigenvalues().cwiseAbs().maxCoeff();
  }
  /// Critical gain: spectral radius 1, by bisection (ρ is monotone in kp beyond the damped range).
  [[nodiscard]] double criticalGain() const {
    double lo = 0.0;
    double hi = 1.0;
    while (spectralRadius(hi) < 1.0) hi *= 2.0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (spectralRadius(mid) < 1.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  /// PID on the sampled loop, step r = 1 from rest; metrics and cost as the robot evaluator.
  [[nodiscard]] Evaluation evaluate(const Gains& g, double duration) const {
    Evaluation ev;
    ev.gains = g;
    Eigen::Vector2d s = Eigen::Vector2d::Zero();
    double integral = 0.0;
    const int n = static_cast<int>(std::lround(duration / period));
    std::vector<double> y;
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) * period;
      const double e = 1.0 - s[0];
      ev.times.push_back(t);
      ev.error.push_back(e);
      y.push_back(s[0]);
      if (!std::isfinite(s[0]) || std::abs(s[0]) > 100.0) {
        ev.unstable = true;
        ev.failure = "diverged";
        ev.cost = CostWeights{}.failure_penalty;
        return ev;
      }
      integral += period * e;
      const double u =
          g.kp * e - g.kd * s[1] + g.ki * integral + k * 1.0;  // + elastic feed-forward
      s = phi * s + gamma * u;
    }
    auto metrics = experiment::computeStepMetrics(ev.times, y, {0.0, 1.0, 0.0});
    if (!metrics) return ev;
    ev.ok = true;
    ev.metrics = *metrics;
    ev.cost = tuningCost(ev, CostWeights{}, duration);
    return ev;
  }
};

TEST(TuningTest, SustainedOscillationDetection) {
  std::vector<double> t, steady, decaying, growing, monotone, tiny;
  for (int i = 0; i <= 500; ++i) {
    const double ti = 0.01 * i;
    t.push_back(ti);
    const double s = std::sin(2.0 * std::numbers::pi * 3.0 * ti);
    steady.push_back(0.3 * s);
    decaying.push_back(0.3 * std::exp(-1.5 * ti) * s);
    growing.push_back(0.01 * std::exp(0.5 * ti) * s);
    monotone.push_back(std::exp(-ti));
    tiny.push_back(1e-4 * s);
  }
  EXPECT_TRUE(hasSustainedOscillation(t, steady));
  EXPECT_TRUE(hasSustainedOscillation(t, growing));
  EXPECT_FALSE(hasSustainedOscillation(t, decaying));
  EXPECT_FALSE(hasSustainedOscillation(t, monotone));
  EXPECT_FALSE(hasSustainedOscillation(t, tiny));  // below min_amplitude
  OscillationOptions loose;
  loose.min_amplitude = 1e-5;
  EXPECT_TRUE(hasSustainedOscillation(t, tiny, loose));
}

TEST(TuningTest, CostWeighsTheMetrics) {
  Evaluation ev;
  ev.ok = true;
  ev.metrics.steady_state_error = -0.5;
  ev.metrics.settling_time = 1.25;
  ev.metrics.overshoot = 3.0;
  ev.metrics.settled = true;
  CostWeights w;
  w.steady_state_error = 4.0;
  w.settling_time = 2.0;
  w.overshoot = 0.5;
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0), 4.0 * 0.5 + 2.0 * 1.25 + 0.5 * 3.0);
  ev.metrics.settled = false;  // t_s := duration, plus the penalty
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0), 2.0 + 2.0 * 5.0 + 1.5 + w.unsettled_penalty);
  ev.ok = false;
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0), w.failure_penalty);

  // Within the constraints: the saturation term is linear in the saturated share.
  ev.ok = true;
  ev.metrics.settled = true;
  const double base = tuningCost(ev, w, 5.0);
  EXPECT_EQ(ev.saturatedPercent(), 0.0);  // no ticks: nothing counted
  ev.ticks = 500;
  ev.saturation.speed = 5;    // 1 % of the intervals
  ev.saturation.current = 3;  // the largest kind counts, not the sum
  ev.saturation.tension = 4;
  EXPECT_DOUBLE_EQ(ev.saturatedPercent(), 1.0);
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0), base + w.saturation * 1.0);
  EXPECT_TRUE(satisfiesConstraints(ev, w));
  EXPECT_EQ(constraintViolations(ev, w), "");
  // Beyond the saturation bound (2 %): the steep penalty on top of the linear term.
  ev.saturation.speed = 20;  // 4 %
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0),
                   base + w.saturation * 4.0 + w.violation_penalty + w.violation_slope * 2.0);
  EXPECT_FALSE(satisfiesConstraints(ev, w));
  EXPECT_NE(constraintViolations(ev, w).find("saturated 4 % of the control intervals > 2 %"),
            std::string::npos)
      << constraintViolations(ev, w);
  // Beyond the overshoot bound (5 %) alone.
  ev.saturation = {};
  ev.metrics.overshoot = 6.0;
  EXPECT_DOUBLE_EQ(tuningCost(ev, w, 5.0),
                   base + w.overshoot * 3.0 + w.violation_penalty + w.violation_slope * 1.0);
  EXPECT_FALSE(satisfiesConstraints(ev, w));
  EXPECT_EQ(constraintViolations(ev, w), "overshoot 6 % > 5 %");
  ev.metrics.overshoot = 5.0;  // at the bound: within
  EXPECT_TRUE(satisfiesConstraints(ev, w));
  // A feasible run costs less than any infeasible one (the constraints dominate the weights).
  Evaluation worst_feasible = ev;
  worst_feasible.metrics.steady_state_error = 100.0;
  worst_feasible.metrics.settled = false;
  worst_feasible.ticks = 500;
  worst_feasible.saturation.current = 10;  // 2 %, at the bound
  Evaluation barely_infeasible = ev;
  barely_infeasible.metrics.overshoot = 5.001;
  EXPECT_LT(tuningCost(worst_feasible, w, 5.0), tuningCost(barely_infeasible, w, 5.0));
  ev.metrics.overshoot = 3.0;

  EXPECT_EQ(formatGains({1.5, 0.25, 3.0}, true), "kp=1.5,kd=0.25,ki=3");
  EXPECT_EQ(formatGains({1.5, 0.25, 3.0}, false), "kp=1.5,kd=0.25");
  EXPECT_EQ(*parseOptimizerAlgorithm("subplex"), OptimizerAlgorithm::kSubplex);
  EXPECT_EQ(*parseOptimizerAlgorithm("bobyqa"), OptimizerAlgorithm::kBobyqa);
  EXPECT_FALSE(parseOptimizerAlgorithm("cmaes"));
}

TEST(TuningTest, Algorithm1FindsTheDiscreteCriticalGainOfASpringMass) {
  const SpringMass plant;
  const double ku_true = plant.criticalGain();
  ASSERT_GT(ku_true, 1.0);
  // The eigenvalue computation and the simulation agree on both sides of the limit.
  const Evaluation above = plant.evaluate({1.05 * ku_true, 0.0, 0.0}, 4.0);
  const Evaluation below = plant.evaluate({0.7 * ku_true, 0.0, 0.0}, 4.0);
  EXPECT_TRUE(above.unstable || hasSustainedOscillation(above.times, above.error));
  EXPECT_FALSE(below.unstable || hasSustainedOscillation(below.times, below.error));
  EXPECT_TRUE(plant.evaluate({2.0 * ku_true, 0.0, 0.0}, 4.0).unstable);

  Algorithm1Options o;
  o.initial = {0.5, 0.0, 0.0};
  o.kd_start = 0.001;
  o.ki_start = 0.5;
  const Evaluator eval = [&](const Gains& g) { return plant.evaluate(g, 4.0); };
  auto r = runAlgorithm1(eval, o);
  ASSERT_TRUE(r) << r.error().message;
  // Bracket after 5 geometric bisections of a ×1.5 step: ratio 1.5^(1/32) ≈ 1.013. The detection
  // (amplitude ratio ≥ 0.8 over half of a 2 s window) accepts oscillations decaying slower than
  // ln(1/0.8)/1 s ≈ 0.22 /s, i.e. |ρ| ≥ exp(−0.0022) per tick: a few % below K_u.
  EXPECT_NEAR(r->critical_gain / ku_true, 1.0, 0.05)
      << "K_u = " << r->critical_gain << ", discrete eigenvalues: " << ku_true;
  std::printf("K_u: Algorithm 1 %.6g, discrete eigenvalues %.6g\n", r->critical_gain, ku_true);
  EXPECT_DOUBLE_EQ(r->gains.kp, 0.6 * r->critical_gain);
  ASSERT_TRUE(r->evaluation.ok);
  EXPECT_TRUE(r->evaluation.metrics.settled);
  EXPECT_LE(r->evaluation.metrics.overshoot, o.overshoot_threshold);
  EXPECT_LT(std::abs(r->evaluation.metrics.steady_state_error), 1.0);
  // The trace records every stage in order and ends with the result.
  ASSERT_FALSE(r->trace.empty());
  EXPECT_EQ(r->trace.front().stage, TuningStage::kCriticalGain);
  EXPECT_EQ(r->trace.back().stage, TuningStage::kFinal);
  bool saw_d = false, saw_i = false;
  for (const auto& s : r->trace) {
    saw_d = saw_d || s.stage == TuningStage::kDerivative;
    saw_i = saw_i || s.stage == TuningStage::kIntegral;
  }
  EXPECT_TRUE(saw_d);
  EXPECT_TRUE(saw_i);

  // The optimiser starts from Algorithm 1 and never ends above its cost.
  OptimizerOptions oo;
  oo.max_evaluations = 60;
  auto opt = optimizeGains(eval, r->gains, oo);
  ASSERT_TRUE(opt) << opt.error().message;
  EXPECT_LE(opt->evaluation.cost, r->evaluation.cost);
  EXPECT_LE(opt->evaluations, oo.max_evaluations);
}

TEST(TuningTest, Algorithm1FailsWithoutOscillation) {
  // A plant that never oscillates: the evaluator always returns a settled first-order response.
  const Evaluator calm = [](const Gains& g) {
    Evaluation ev;
    ev.gains = g;
    ev.ok = true;
    ev.metrics.settled = true;
    for (int i = 0; i <= 100; ++i) {
      ev.times.push_back(0.01 * i);
      ev.error.push_back(std::exp(-0.1 * i));
    }
    return ev;
  };
  Algorithm1Options o;
  o.max_kp_steps = 5;
  auto r = runAlgorithm1(calm, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no sustained oscillation"), std::string::npos);
  o.backoff = 1.2;
  EXPECT_FALSE(runAlgorithm1(calm, o));
  EXPECT_FALSE(optimizeGains(calm, {1.0, 0.0, 1.0}));  // kd = 0 cannot be optimised in log space
}

// ---------------------------------------------------------------------------------------------
// SV1, PID+, target (0.2, 0, 0): Algorithm 1 produces stable gains; NLopt does not do worse.
struct Sv1Problem {
  Model model = buildModel(loadRobot("sv1").value()).value();
  control::SetpointReference reference =
      control::SetpointReference::create(model, {{(VectorX(3) << 0.2, 0.0, 0.0).finished(), 3.0}})
          .value();
  TuningProblem problem;
  Sv1Problem() {
    problem.controller_model = &model;
    problem.law = control::ControlLaw::kPidPlus;
    problem.reference = &reference;
    problem.duration = 3.0;
  }
};

TEST(TuningTest, EvaluateGainsOnSv1) {
  Sv1Problem p;
  p.problem.path = loop::ControlPath::kTorque;  // the ideal path: no motor, no saturation
  // PID+ overshoots 7 % and creeps back into the ±2 % band of the target at 3.24 s: a 5 s record
  // shows it settled (3 s ends before it).
  p.problem.duration = 5.0;
  const Evaluation good = evaluateGains(p.problem, {15.0, 0.5, 10.0});
  ASSERT_TRUE(good.ok) << good.failure;
  EXPECT_TRUE(good.metrics.settled);
  EXPECT_LT(std::abs(good.metrics.steady_state_error), 2.0);  // 0.8 %: still converging at 5 s
  EXPECT_NEAR(good.cost, tuningCost(good, p.problem.weights, p.problem.duration), 1e-12);
  ASSERT_EQ(good.times.size(), good.error.size());
  EXPECT_DOUBLE_EQ(good.error.front(), 1.0);  // normalised error at rest
  EXPECT_EQ(good.ticks, 501);                 // 5 s at 100 Hz, both ends logged
  EXPECT_FALSE(good.saturation.any());        // no motor on the torque path
  // A proportional gain far beyond the sampled loop's limit is flagged as unstable.
  const Evaluation bad = evaluateGains(p.problem, {1e5, 0.0, 0.0});
  EXPECT_FALSE(bad.ok);
  EXPECT_TRUE(bad.unstable);
  EXPECT_DOUBLE_EQ(bad.cost, p.problem.weights.failure_penalty);
  // Invalid gains are a failure, not a crash.
  const Evaluation invalid = evaluateGains(p.problem, {-1.0, 0.5, 1.0});
  EXPECT_FALSE(invalid.ok);
  EXPECT_FALSE(invalid.unstable);
  EXPECT_NE(invalid.failure.find("kp"), std::string::npos);
}

// The stack path: the same problem through sensors, estimator, allocation and quantised,
// current-limited motors. Good gains still settle; the unstable gain is still flagged.
TEST(TuningTest, EvaluateGainsOnSv1StackPath) {
  Sv1Problem p;
  p.problem.path = loop::ControlPath::kStack;
  p.problem.duration = 5.0;  // in the ±2 % band of the target from 3.45 s
  const Evaluation good = evaluateGains(p.problem, {15.0, 0.5, 10.0});
  ASSERT_TRUE(good.ok) << good.failure;
  EXPECT_TRUE(good.metrics.settled);
  EXPECT_LT(std::abs(good.metrics.steady_state_error), 5.0);
  EXPECT_DOUBLE_EQ(good.error.front(), 1.0);
  const Evaluation torque = [&] {
    TuningProblem q = p.problem;
    q.path = loop::ControlPath::kTorque;
    return evaluateGains(q, {15.0, 0.5, 10.0});
  }();
  ASSERT_TRUE(torque.ok) << torque.failure;
  // Not the torque path's run: the stack path's quantisation and estimation leave a trace.
  EXPECT_NE(good.error, torque.error);
  // The unstable gain runs on the ideal actuator: the check is that the evaluation flags a
  // diverging loop. The real motor bounds the loop instead: its stall cap bounds every tension and
  // its torque–speed line, F ≤ (τ_stall/r)(1 − s/s₀), acts as a damper on a retracting tendon, so
  // K_P = 1e5 without K_D no longer diverges on it (evaluated ok, not unstable); that is the
  // actuator's physics, not the detector's subject.
  TuningProblem ideal = p.problem;
  ideal.plant.torque_limit = false;
  ideal.plant.speed_limit = false;
  const Evaluation bad = evaluateGains(ideal, {1e5, 0.0, 0.0});
  EXPECT_FALSE(bad.ok);
  EXPECT_TRUE(bad.unstable);
}

// The saturation term on the simulated motors: a proportional gain of 1e4 N·m/rad asks for
// 2000 N·m on the 0.2 rad step, far beyond k_t · Current Limit = 2.6 N·m/A · 1.743 A, so the goal
// current sits at the limit from the first tick on; it is counted, and the cost carries it.
TEST(TuningTest, SaturationTermCountsTheCurrentLimit) {
  Sv1Problem p;
  p.problem.duration = 1.0;
  ASSERT_EQ(p.problem.path, loop::ControlPath::kStack);  // the default
  const Evaluation huge = evaluateGains(p.problem, {1e4, 1.0, 1.0});
  ASSERT_TRUE(huge.ok) << huge.failure;  // the real motor bounds the loop (see above)
  EXPECT_EQ(huge.ticks, 101);
  EXPECT_GE(huge.saturation.current, 1);
  EXPECT_GE(huge.saturation.tension, huge.saturation.current);  // 4.5 N·m > 3.4 N·m stall
  EXPECT_GT(huge.saturatedPercent(), p.problem.weights.saturation_bound);
  EXPECT_FALSE(satisfiesConstraints(huge, p.problem.weights));
  CostWeights no_saturation = p.problem.weights;
  no_saturation.saturation = 0.0;
  no_saturation.saturation_bound = 100.0;
  const double s = huge.saturatedPercent();
  const CostWeights& w = p.problem.weights;
  EXPECT_NEAR(huge.cost - tuningCost(huge, no_saturation, p.problem.duration),
              w.saturation * s + w.violation_penalty + w.violation_slope * (s - w.saturation_bound),
              1e-9);
  // Moderate gains stay off the current limit; the torque path has no motor to count.
  const Evaluation moderate = evaluateGains(p.problem, {1.0, 0.1, 0.1});
  ASSERT_TRUE(moderate.ok) << moderate.failure;
  EXPECT_EQ(moderate.saturation.current, 0);
  TuningProblem torque = p.problem;
  torque.path = loop::ControlPath::kTorque;
  const Evaluation ideal = evaluateGains(torque, {1e4, 1.0, 1.0});
  EXPECT_FALSE(ideal.saturation.any());
}

// The tuner on the stack path (default): Algorithm 1 lands on the real motor's limits, the
// constraint back-off and NLopt end within the constraints. Short (2 s) runs, coarse steps and a
// small budget keep it quick.
TEST(TuningTest, TunedGainsOnTheStackPathSatisfyTheConstraints) {
  Sv1Problem p;
  p.problem.duration = 2.0;
  const CostWeights& w = p.problem.weights;
  const Evaluator eval = makeEvaluator(p.problem);
  Algorithm1Options o;
  o.kp_growth = 2.0;
  o.kp_refinements = 2;
  auto alg1 = runAlgorithm1(eval, o);
  ASSERT_TRUE(alg1) << alg1.error().message;
  // Algorithm 1 knows no actuator: its gains drive the motor into its limits.
  EXPECT_FALSE(satisfiesConstraints(alg1->evaluation, w))
      << formatGains(alg1->gains, true) << ": " << alg1->evaluation.metrics.overshoot << " %, "
      << alg1->evaluation.saturatedPercent() << " % saturated";
  auto backed = backOffToConstraints(eval, *alg1, w);
  ASSERT_TRUE(backed) << backed.error().message;
  ASSERT_TRUE(satisfiesConstraints(backed->evaluation, w))
      << constraintViolations(backed->evaluation, w);
  EXPECT_LT(backed->gains.kp, alg1->gains.kp);
  OptimizerOptions oo;
  oo.max_evaluations = 15;
  oo.bound_factor = 100.0;
  oo.initial_step = 1.0;
  auto opt = optimizeGains(eval, backed->gains, oo);
  ASSERT_TRUE(opt) << opt.error().message;
  EXPECT_LE(opt->evaluation.cost, backed->evaluation.cost);
  const Evaluation& r = opt->evaluation;
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_TRUE(satisfiesConstraints(r, w)) << constraintViolations(r, w);
  EXPECT_LE(r.metrics.overshoot, w.overshoot_bound);
  EXPECT_LE(r.saturatedPercent(), w.saturation_bound);
  // The reported evaluation is that of the reported gains (deterministic re-run).
  const Evaluation again = eval(opt->gains);
  EXPECT_DOUBLE_EQ(again.cost, r.cost);
  EXPECT_EQ(again.saturation.current, r.saturation.current);
  EXPECT_EQ(again.saturation.tension, r.saturation.tension);
  EXPECT_EQ(again.saturation.speed, r.saturation.speed);
  std::printf(
      "stack-path PID+ on SV1 (2 s): %s, cost %.4g, OS %.3g %%, saturated %.3g %%, %d + %d "
      "+ %d evaluations\n",
      formatGains(opt->gains, true).c_str(),
      r.cost,
      r.metrics.overshoot,
      r.saturatedPercent(),
      alg1->evaluations,
      backed->evaluations - alg1->evaluations,
      opt->evaluations);
}

TEST(TuningTest, BackOffLeavesFeasibleGainsAlone) {
  CostWeights w;
  int calls = 0;
  const Evaluator eval = [&](const Gains& g) {
    ++calls;
    Evaluation ev;
    ev.gains = g;
    ev.ok = true;
    ev.metrics.settled = true;
    ev.ticks = 100;
    ev.metrics.overshoot = g.ki > 1.0 ? 10.0 : 0.0;  // integral overshoot above K_I = 1
    ev.saturation.current = g.kp > 10.0 ? 50 : 0;    // current limit above K_P = 10
    return ev;
  };
  TuningResult start;
  start.gains = {5.0, 1.0, 0.5};
  start.evaluation = eval(start.gains);
  auto same = backOffToConstraints(eval, start, w);
  ASSERT_TRUE(same);
  EXPECT_EQ(calls, 1);
  EXPECT_DOUBLE_EQ(same->gains.kp, 5.0);
  // Saturated: all gains × 0.8 until K_P ≤ 10; then overshoot: K_I × 0.8, K_D / 0.8, K_P kept.
  start.gains = {20.0, 1.0, 4.0};
  start.evaluation = eval(start.gains);
  auto r = backOffToConstraints(eval, start, w);
  ASSERT_TRUE(r);
  ASSERT_TRUE(satisfiesConstraints(r->evaluation, w));
  // 20 · 0.8⁴ = 8.19 (4 steps), K_I 4 · 0.8⁴ = 1.64 → 1.64 · 0.8³ = 0.84 (3 more steps).
  EXPECT_NEAR(r->gains.kp, 20.0 * std::pow(0.8, 4), 1e-12);
  EXPECT_NEAR(r->gains.ki, 4.0 * std::pow(0.8, 7), 1e-12);
  EXPECT_NEAR(r->gains.kd, 1.0 * std::pow(0.8, 4) / std::pow(0.8, 3), 1e-12);
  EXPECT_EQ(r->trace.size(), 7U);
  ConstraintBackoffOptions bad;
  bad.factor = 1.0;
  EXPECT_FALSE(backOffToConstraints(eval, start, w, bad));
}

TEST(TuningTest, Algorithm1AndNloptOnSv1PidPlus) {
  Sv1Problem p;
  const Evaluator eval = makeEvaluator(p.problem);
  Algorithm1Options o;
  o.initial = {2.0, 0.0, 0.0};
  o.kp_growth = 2.0;
  o.kp_refinements = 3;
  o.kd_start = 0.05;
  o.ki_start = 1.0;
  o.ki_growth = 2.0;
  auto r = runAlgorithm1(eval, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GT(r->critical_gain, 0.0);
  EXPECT_LT(r->gains.kp, r->critical_gain);
  ASSERT_TRUE(r->evaluation.ok) << r->evaluation.failure;
  EXPECT_TRUE(r->evaluation.metrics.settled);
  EXPECT_FALSE(r->evaluation.unstable);
  EXPECT_GT(r->gains.ki, 0.0);
  // The critical gain really is beyond the stability limit, 0.6 K_u is not.
  const Evaluation at_ku = eval({r->critical_gain, o.initial.kd, 0.0});
  EXPECT_TRUE(at_ku.unstable || hasSustainedOscillation(at_ku.times, at_ku.error));

  OptimizerOptions oo;
  oo.max_evaluations = 30;
  auto opt = optimizeGains(eval, r->gains, oo);
  ASSERT_TRUE(opt) << opt.error().message;
  EXPECT_LE(opt->evaluation.cost, r->evaluation.cost);
  EXPECT_TRUE(opt->evaluation.ok);
}

}  // namespace
}  // namespace softshape::ident
