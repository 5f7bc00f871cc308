// `softshape tune`: the thesis's Algorithm 1 and/or an NLopt tuner on the simulated robot.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <limits>
#include <memory>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/ident/tuning.hpp"
#include "softshape/loop/backend.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct TuneArgs {
  std::string robot{"sv2"};
  std::string controller{"pidplus"};
  std::string target;
  std::string passive_target;
  std::string method{"both"};
  std::string optimizer{"neldermead"};
  std::string start_gains;
  std::string path{"torque"};
  double duration{5.0};
  int max_evaluations{80};
  double w_ss{ident::CostWeights{}.steady_state_error};
  double w_ts{ident::CostWeights{}.settling_time};
  double w_os{ident::CostWeights{}.overshoot};
  bool verbose{false};
};

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape tune: %s\n", message.c_str());
  return 2;
}

std::string timeText(double t) {
  return std::isfinite(t) ? fmt::format("{:.3f}", t) : std::string("not settled");
}

void printTrace(const ident::TuningResult& r, bool with_integral) {
  std::printf("  %-16s %-36s %10s %9s %12s %9s  %s\n",
              "stage",
              "gains",
              "cost",
              "e_ss %",
              "t_s [s]",
              "OS %",
              "note");
  for (const auto& s : r.trace) {
    std::printf("  %-16s %-36s %10.4g %9.3g %12s %9.3g  %s%s\n",
                ident::toString(s.stage),
                ident::formatGains(s.gains, with_integral).c_str(),
                s.cost,
                s.steady_state_error,
                timeText(s.settling_time).c_str(),
                s.overshoot,
                s.oscillating ? "[oscillating] " : "",
                s.note.c_str());
  }
}

void printResult(const char* title, const ident::TuningResult& r, bool with_integral) {
  const auto& ev = r.evaluation;
  std::printf("%s: %s\n", title, ident::formatGains(r.gains, with_integral).c_str());
  if (!ev.ok) {
    std::printf("  run failed: %s (cost %.4g)\n", ev.failure.c_str(), ev.cost);
    return;
  }
  const auto& m = ev.metrics;
  std::printf(
      "  cost %.4g | e_ss %.4g %% | t_s %s s | overshoot %.4g %% | peak time %.3f s | "
      "%d evaluations\n",
      ev.cost,
      m.steady_state_error,
      timeText(m.settled ? m.settling_time : std::numeric_limits<double>::infinity()).c_str(),
      m.overshoot,
      m.peak_time,
      r.evaluations);
}

int runTune(const TuneArgs& a) {
  auto model_or = loadModel(a.robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;
  auto law = control::parseControlLaw(a.controller);
  if (!law) return fail("option --controller: " + law.error().message);
  const bool with_integral = control::hasIntegral(*law);
  if (a.method != "alg1" && a.method != "nlopt" && a.method != "both")
    return fail("option --method: value '" + a.method + "': expected alg1, nlopt or both");
  auto algorithm = ident::parseOptimizerAlgorithm(a.optimizer);
  if (!algorithm) return fail("option --optimizer: " + algorithm.error().message);
  auto path = loop::controlPathFromName(a.path);
  if (!path) return fail("option --path: " + path.error().message);

  std::vector<control::Setpoint> setpoints(1);
  control::TargetSpace space = control::TargetSpace::kActuated;
  std::string target_text = a.target;
  std::string passive_text = a.passive_target;
  if (target_text.empty() && passive_text.empty()) {
    // The thesis's tuning targets (MG): q = (0.2, 0, 0) on SV1, q_u = (0.3, 0, …) on SV2.
    if (model.numUnactuated() > 0) {
      passive_text = "0.3";
      for (int i = 1; i < model.numUnactuated(); ++i) passive_text += ",0";
    } else {
      target_text = "0.2";
      for (int i = 1; i < model.numActuated(); ++i) target_text += ",0";
    }
  }
  if (!passive_text.empty()) {
    auto t = parseVector("--passive-target", passive_text, model.numUnactuated());
    if (!t) return fail(t.error().message);
    setpoints[0].target = *t;
    space = control::TargetSpace::kPassive;
  } else {
    auto t = parseVector("--target", target_text, model.numActuated());
    if (!t) return fail(t.error().message);
    setpoints[0].target = *t;
  }
  setpoints[0].hold_time = a.duration;
  auto reference = control::SetpointReference::create(model, setpoints, space);
  if (!reference) return fail(reference.error().message);

  ident::TuningProblem problem;
  problem.controller_model = &model;
  problem.law = *law;
  problem.reference = &*reference;
  problem.duration = a.duration;
  problem.path = *path;
  problem.weights.steady_state_error = a.w_ss;
  problem.weights.settling_time = a.w_ts;
  problem.weights.overshoot = a.w_os;
  const ident::Evaluator evaluate = ident::makeEvaluator(problem);

  std::printf(
      "softshape tune: robot %s, controller %s, path %s, target %s (%s), %.3g s, cost = %.3g "
      "|e_ss %%| + %.3g t_s + %.3g OS %%\n",
      model.name.c_str(),
      a.controller.c_str(),
      loop::toString(*path),
      (passive_text.empty() ? target_text : passive_text).c_str(),
      passive_text.empty() ? "actuated" : "passive",
      a.duration,
      a.w_ss,
      a.w_ts,
      a.w_os);

  ident::Gains start;
  bool have_start = false;
  if (!a.start_gains.empty()) {
    control::ControllerConfig cfg;
    if (auto s = control::parseGains(a.start_gains, cfg); !s)
      return fail("option --start-gains: " + s.message());
    if (cfg.kp.size() != 1 || cfg.kd.size() != 1 || (with_integral && cfg.ki.size() != 1))
      return fail("option --start-gains: expected scalar kp, kd" +
                  std::string(with_integral ? ", ki" : ""));
    start = {cfg.kp[0], cfg.kd[0], with_integral ? cfg.ki[0] : 0.0};
    have_start = true;
  }

  double alg1_cost = 0.0;
  if (a.method != "nlopt" || !have_start) {
    ident::Algorithm1Options o;
    o.has_integral = with_integral;
    auto r = ident::runAlgorithm1(evaluate, o);
    if (!r) {
      std::fprintf(stderr, "softshape tune: Algorithm 1 failed: %s\n", r.error().message.c_str());
      return 1;
    }
    if (a.method != "nlopt") {
      if (a.verbose) {
        std::printf("Algorithm 1 trace:\n");
        printTrace(*r, with_integral);
      }
      std::printf("critical gain K_u = %.6g\n", r->critical_gain);
      printResult("Algorithm 1", *r, with_integral);
    }
    alg1_cost = r->evaluation.cost;
    if (!have_start) start = r->gains;
  }
  if (a.method != "alg1") {
    ident::OptimizerOptions oo;
    oo.algorithm = *algorithm;
    oo.has_integral = with_integral;
    oo.max_evaluations = a.max_evaluations;
    if (start.kd <= 0.0) start.kd = 1e-3;
    if (with_integral && start.ki <= 0.0) start.ki = 1e-3;
    auto r = ident::optimizeGains(evaluate, start, oo);
    if (!r) return fail(r.error().message);
    if (a.verbose) {
      std::printf("%s improvements:\n", a.optimizer.c_str());
      printTrace(*r, with_integral);
    }
    printResult(fmt::format("NLopt ({})", a.optimizer).c_str(), *r, with_integral);
    if (a.method == "both")
      std::printf("NLopt cost %.4g vs Algorithm 1 %.4g (%.1f %% lower)\n",
                  r->evaluation.cost,
                  alg1_cost,
                  alg1_cost > 0.0 ? 100.0 * (1.0 - r->evaluation.cost / alg1_cost) : 0.0);
  }
  return 0;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

void addTuneCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand(
      "tune", "Tune a controller on the simulated robot (thesis Algorithm 1 and/or NLopt)");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option(
         "--controller", args->controller, "pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly")
      ->capture_default_str();
  cmd->add_option("--target",
                  args->target,
                  "actuated target q̄_a (rad, rad, m); default 0.2,0,0 on robots without passive "
                  "segments");
  cmd->add_option("--passive-target",
                  args->passive_target,
                  "passive target q̄_u (rad); default 0.3,0 on robots with passive segments");
  cmd->add_option("--method", args->method, "alg1, nlopt or both")->capture_default_str();
  cmd->add_option("--optimizer", args->optimizer, "neldermead, subplex or bobyqa")
      ->capture_default_str();
  cmd->add_option("--start-gains",
                  args->start_gains,
                  "NLopt start kp=..,kd=..[,ki=..] (default: Algorithm 1's result)");
  cmd->add_option("--path",
                  args->path,
                  "torque: the state to the controller, τ as a generalised force; stack: sensors "
                  "→ ControlStack → currents with the actuator limits (the rig's path)")
      ->capture_default_str()
      ->check(oneOf({"torque", "stack"}));
  cmd->add_option("--duration", args->duration, "simulated time per evaluation [s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, experiment::kMaxDuration, "s", true));
  cmd->add_option("--max-evals", args->max_evaluations, "NLopt evaluation budget, ≥ 1")
      ->capture_default_str()
      ->check(integerIn(1));
  cmd->add_option("--w-ss", args->w_ss, "cost weight per % steady-state error, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--w-ts", args->w_ts, "cost weight per s settling time, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--w-os", args->w_os, "cost weight per % overshoot, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_flag("--verbose,-v", args->verbose, "print every tuning step");
  cmd->callback([args, &exit_code]() { exit_code = runTune(*args); });
}

const SubcommandRegistrar kRegistrar{40, addTuneCommand};

}  // namespace
}  // namespace softshape::cli
