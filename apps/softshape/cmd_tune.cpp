// `softshape tune`: the thesis's Algorithm 1 and/or an NLopt tuner on the simulated robot.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/core/version.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/experiment/spec_writer.hpp"
#include "softshape/ident/tuning.hpp"
#include "softshape/loop/backend.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/log.hpp"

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
  std::string path{"stack"};
  double duration{5.0};
  int max_evaluations{80};
  double bound_factor{100.0};
  double initial_step{1.0};
  double w_ss{ident::CostWeights{}.steady_state_error};
  double w_ts{ident::CostWeights{}.settling_time};
  double w_os{ident::CostWeights{}.overshoot};
  double w_sat{ident::CostWeights{}.saturation};
  double overshoot_bound{ident::CostWeights{}.overshoot_bound};
  double saturation_bound{ident::CostWeights{}.saturation_bound};
  std::string out;
  bool force{false};
  bool verbose{false};
};

/// The control period of every tuning run [s] (100 Hz, the thesis's and the specs' rate).
constexpr double kControlPeriod = 0.01;

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape tune: %s\n", message.c_str());
  return kExitUsage;
}

std::string timeText(double t) {
  return std::isfinite(t) ? fmt::format("{:.3f}", t) : std::string("not settled");
}

/// "1.013 s" or "not settled".
std::string settlingText(const experiment::StepMetrics& m) {
  return m.settled ? fmt::format("{:.3f} s", m.settling_time) : std::string("not settled");
}

/// The table label of a law, as in the built-in specs (Tables IV–VII).
std::string lawLabel(control::ControlLaw law) {
  switch (law) {
    case control::ControlLaw::kPd:
      return "PD";
    case control::ControlLaw::kPid:
      return "PID";
    case control::ControlLaw::kPdPlus:
      return "PD+";
    case control::ControlLaw::kPidPlus:
      return "PID+";
    case control::ControlLaw::kPSatIDTanh:
      return "P-SatI-D s_t";
    case control::ControlLaw::kPSatIDPoly:
      return "P-SatI-D s_p";
  }
  return control::toString(law);
}

/// "all" or a comma-separated list of law names, each once.
Expected<std::vector<control::ControlLaw>> parseLaws(const std::string& text) {
  if (text == "all")
    return std::vector<control::ControlLaw>{control::ControlLaw::kPd,
                                            control::ControlLaw::kPid,
                                            control::ControlLaw::kPdPlus,
                                            control::ControlLaw::kPidPlus,
                                            control::ControlLaw::kPSatIDTanh,
                                            control::ControlLaw::kPSatIDPoly};
  std::vector<control::ControlLaw> laws;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    auto law = control::parseControlLaw(item);
    if (!law) return Error{law.error().message + " (or all)"};
    if (std::find(laws.begin(), laws.end(), *law) != laws.end())
      return Error{"controller '" + item + "' is given twice"};
    laws.push_back(*law);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return laws;
}

/// Gains rounded to 4 significant digits (what a spec file shows).
ident::Gains rounded(const ident::Gains& g) {
  const auto r = [](double x) {
    if (!(x > 0.0) || !std::isfinite(x)) return x;
    return std::stod(fmt::format("{:.4g}", x));
  };
  return {r(g.kp), r(g.kd), r(g.ki)};
}

void printTrace(const ident::TuningResult& r, bool with_integral) {
  std::printf("  %-16s %-36s %10s %9s %12s %9s %7s  %s\n",
              "stage",
              "gains",
              "cost",
              "e_ss %",
              "t_s [s]",
              "OS %",
              "sat %",
              "note");
  for (const auto& s : r.trace) {
    std::printf("  %-16s %-36s %10.4g %9.3g %12s %9.3g %7.3g  %s%s\n",
                ident::toString(s.stage),
                ident::formatGains(s.gains, with_integral).c_str(),
                s.cost,
                s.steady_state_error,
                timeText(s.settling_time).c_str(),
                s.overshoot,
                s.saturated,
                s.oscillating ? "[oscillating] " : "",
                s.note.c_str());
  }
}

std::string saturationText(const ident::Evaluation& ev) {
  return fmt::format("saturated {:.3g} % of {} ticks (current {}, tension {}, speed {})",
                     ev.saturatedPercent(),
                     ev.ticks,
                     ev.saturation.current,
                     ev.saturation.tension,
                     ev.saturation.speed);
}

void printEvaluation(const char* title,
                     const ident::Gains& gains,
                     const ident::Evaluation& ev,
                     int evaluations,
                     bool with_integral) {
  std::printf("%s: %s\n", title, ident::formatGains(gains, with_integral).c_str());
  if (!ev.ok) {
    std::printf("  run failed: %s (cost %.4g)\n", ev.failure.c_str(), ev.cost);
    return;
  }
  const auto& m = ev.metrics;
  std::printf(
      "  cost %.4g | e_ss %.4g %% | t_s %s | overshoot %.4g %% | peak time %s | %s | "
      "%d evaluations\n",
      ev.cost,
      m.steady_state_error,
      settlingText(m).c_str(),
      m.overshoot,
      std::isfinite(m.peak_time) ? fmt::format("{:.3f} s", m.peak_time).c_str() : "—",
      saturationText(ev).c_str(),
      evaluations);
}

/// One tuned law: what goes into the spec and its header.
struct TunedLaw {
  control::ControlLaw law{control::ControlLaw::kPd};
  ident::Gains gains;
  ident::Evaluation evaluation;
  int evaluations{0};
};

/// Algorithm 1 and/or NLopt for one law, then the constraint back-off; the result is within the
/// constraints or an Error says why not.
Expected<TunedLaw> tuneLaw(const TuneArgs& a,
                           const ident::TuningProblem& problem,
                           ident::OptimizerAlgorithm algorithm,
                           const ident::Gains* start_gains) {
  const bool with_integral = control::hasIntegral(problem.law);
  const ident::Evaluator evaluate = ident::makeEvaluator(problem);
  const ident::CostWeights& w = problem.weights;
  int evaluations = 0;
  ident::TuningResult base;
  double alg1_cost = 0.0;
  const bool use_start = start_gains != nullptr && a.method != "alg1";
  if (a.method != "nlopt" || !use_start) {
    ident::Algorithm1Options o;
    o.has_integral = with_integral;
    auto r = ident::runAlgorithm1(evaluate, o);
    if (!r)
      return Error{fmt::format(
          "{}: Algorithm 1 failed: {}", control::toString(problem.law), r.error().message)};
    if (a.method != "nlopt") {
      if (a.verbose) {
        std::printf("Algorithm 1 trace:\n");
        printTrace(*r, with_integral);
      }
      std::printf("critical gain K_u = %.6g\n", r->critical_gain);
      printEvaluation("Algorithm 1", r->gains, r->evaluation, r->evaluations, with_integral);
    }
    alg1_cost = r->evaluation.cost;
    if (use_start)
      evaluations += r->evaluations;
    else
      base = std::move(*r);
  }
  if (use_start) {
    base.gains = *start_gains;
    base.evaluation = evaluate(base.gains);
    base.evaluations = 1;
  }
  if (a.method != "alg1") {
    // NLopt optimises log-gains: K_D and K_I must start > 0.
    if (base.gains.kd <= 0.0 || (with_integral && base.gains.ki < 1e-3)) {
      if (base.gains.kd <= 0.0) base.gains.kd = 1e-3;
      if (with_integral && base.gains.ki < 1e-3) base.gains.ki = 1e-3;
      base.evaluation = evaluate(base.gains);
      ++base.evaluations;
    }
  }
  auto backed = ident::backOffToConstraints(evaluate, base, w);
  if (!backed) return backed.error();
  if (backed->evaluations > base.evaluations) {
    if (a.verbose) {
      std::printf("constraint back-off:\n");
      printTrace(*backed, with_integral);
    }
    printEvaluation("constraint back-off",
                    backed->gains,
                    backed->evaluation,
                    backed->evaluations - base.evaluations,
                    with_integral);
  }
  evaluations += backed->evaluations;
  TunedLaw t{problem.law, backed->gains, backed->evaluation, evaluations};
  if (a.method != "alg1") {
    ident::OptimizerOptions oo;
    oo.algorithm = algorithm;
    oo.has_integral = with_integral;
    oo.max_evaluations = a.max_evaluations;
    oo.bound_factor = a.bound_factor;
    oo.initial_step = a.initial_step;
    auto r = ident::optimizeGains(evaluate, backed->gains, oo);
    if (!r) return r.error();
    if (a.verbose) {
      std::printf("%s improvements:\n", a.optimizer.c_str());
      printTrace(*r, with_integral);
    }
    printEvaluation(fmt::format("NLopt ({})", a.optimizer).c_str(),
                    r->gains,
                    r->evaluation,
                    r->evaluations,
                    with_integral);
    if (a.method == "both")
      std::printf("NLopt cost %.4g vs Algorithm 1 %.4g (%.1f %% lower)\n",
                  r->evaluation.cost,
                  alg1_cost,
                  alg1_cost > 0.0 ? 100.0 * (1.0 - r->evaluation.cost / alg1_cost) : 0.0);
    t.gains = r->gains;
    t.evaluation = r->evaluation;
    t.evaluations += r->evaluations;
  }
  // What a spec shows: 4 significant digits, evaluated again (kept when still within the
  // constraints, so the reported metrics are those of the written gains).
  const ident::Gains g4 = rounded(t.gains);
  const ident::Evaluation ev4 = evaluate(g4);
  ++t.evaluations;
  if (ident::satisfiesConstraints(ev4, w) || !ident::satisfiesConstraints(t.evaluation, w)) {
    t.gains = g4;
    t.evaluation = ev4;
  }
  if (!with_integral) t.gains.ki = 0.0;
  printEvaluation(fmt::format("Result {}", lawLabel(problem.law)).c_str(),
                  t.gains,
                  t.evaluation,
                  t.evaluations,
                  with_integral);
  if (!ident::satisfiesConstraints(t.evaluation, w))
    return Error{fmt::format("{}: no gains within the constraints: {}",
                             control::toString(problem.law),
                             ident::constraintViolations(t.evaluation, w))};
  return t;
}

/// The command that reproduces a run (every setting explicit, --force left out).
std::string commandLine(const TuneArgs& a) {
  std::string c = "softshape tune --robot " + a.robot + " --controller " + a.controller;
  if (!a.target.empty()) c += " --target " + a.target;
  if (!a.passive_target.empty()) c += " --passive-target " + a.passive_target;
  c += " --method " + a.method;
  if (a.method != "alg1") c += " --optimizer " + a.optimizer;
  if (!a.start_gains.empty()) c += " --start-gains " + a.start_gains;
  c += fmt::format(" --path {} --duration {}", a.path, a.duration);
  if (a.method != "alg1")
    c += fmt::format(" --max-evals {} --bound-factor {} --initial-step {}",
                     a.max_evaluations,
                     a.bound_factor,
                     a.initial_step);
  c += fmt::format(
      " --w-ss {} --w-ts {} --w-os {} --w-sat {} --overshoot-bound {} "
      "--saturation-bound {}",
      a.w_ss,
      a.w_ts,
      a.w_os,
      a.w_sat,
      a.overshoot_bound,
      a.saturation_bound);
  if (!a.out.empty()) c += " --out " + a.out;
  return c;
}

std::string vectorText(const VectorX& v) {
  std::string s;
  for (Index i = 0; i < v.size(); ++i) s += (i == 0 ? "" : ", ") + fmt::format("{}", v[i]);
  return s;
}

/// The tuned gains as an SI experiment spec on the tuning's robot, target, duration, rate, path.
Expected<std::string> tunedSpecYaml(const TuneArgs& a,
                                    const Model& model,
                                    const VectorX& target,
                                    bool passive,
                                    loop::ControlPath path,
                                    const std::vector<TunedLaw>& tuned) {
  experiment::ExperimentSpec spec;
  spec.id = "SI";
  spec.title = fmt::format("single set-point ({} = ({})), gains tuned by softshape tune ({} path)",
                           passive ? "q_u" : "q",
                           vectorText(target),
                           loop::toString(path));
  spec.robot = a.robot;
  const auto builtins = listBuiltinRobots();
  if (std::find(builtins.begin(), builtins.end(), a.robot) == builtins.end()) {
    // A robot file: relative to the spec's folder, as parseExperimentFile resolves it.
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path folder = fs::absolute(fs::path(a.out), ec).parent_path();
    const fs::path rel = fs::relative(fs::absolute(fs::path(a.robot), ec), folder, ec);
    if (!ec && !rel.empty()) spec.robot = rel.generic_string();
  }
  spec.target_coordinates =
      passive ? experiment::TargetCoordinates::kPassive : experiment::TargetCoordinates::kActuated;
  spec.reference.push_back({0.0, target, {}});
  spec.duration = a.duration;
  spec.control_rate = 1.0 / kControlPeriod;
  spec.control_path = path;
  std::string header = fmt::format(
      "SI on {} with gains tuned on the simulated robot by softshape {} (git {}):\n"
      "  {}\n"
      "Tuning: thesis Algorithm 1{}, {} path, cost {:g} |e_ss %| + {:g} t_s [s] + {:g} OS % + {:g} "
      "saturated %,\n"
      "constraints overshoot <= {:g} % and saturated <= {:g} % of the control intervals\n"
      "(include/softshape/ident/tuning.hpp). The tuner's metrics of these gains:",
      model.name,
      version(),
      gitHash(),
      commandLine(a),
      a.method == "alg1" ? "" : fmt::format(" then NLopt {}", a.optimizer),
      loop::toString(path),
      a.w_ss,
      a.w_ts,
      a.w_os,
      a.w_sat,
      a.overshoot_bound,
      a.saturation_bound);
  for (const TunedLaw& t : tuned) {
    const bool integral = control::hasIntegral(t.law);
    const auto& m = t.evaluation.metrics;
    header += fmt::format("\n  {:<13} e_ss {:.3g} %, t_s {}, overshoot {:.3g} %, {}",
                          lawLabel(t.law),
                          m.steady_state_error,
                          settlingText(m),
                          m.overshoot,
                          saturationText(t.evaluation));
    experiment::ControllerSpec c;
    c.label = lawLabel(t.law);
    c.law = control::toString(t.law);
    c.kp = VectorX::Constant(1, t.gains.kp);
    c.kd = VectorX::Constant(1, t.gains.kd);
    if (integral) c.ki = VectorX::Constant(1, t.gains.ki);
    spec.controllers.push_back(std::move(c));
  }
  header += fmt::format("\nRun: softshape experiment {} --no-plots", a.out);
  return experiment::experimentYaml(spec, header);
}

int runTune(const TuneArgs& a) {
  auto model_or = loadModel(a.robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;
  auto laws = parseLaws(a.controller);
  if (!laws) return fail("option --controller: " + laws.error().message);
  if (a.method != "alg1" && a.method != "nlopt" && a.method != "both")
    return fail("option --method: value '" + a.method + "': expected alg1, nlopt or both");
  auto algorithm = ident::parseOptimizerAlgorithm(a.optimizer);
  if (!algorithm) return fail("option --optimizer: " + algorithm.error().message);
  auto path = loop::controlPathFromName(a.path);
  if (!path) return fail("option --path: " + path.error().message);
  if (!a.out.empty()) {
    if (auto s = checkOutputFile("--out", a.out, a.force); !s) return fail(s.message());
  }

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

  ident::Gains start;
  bool have_start = false;
  if (!a.start_gains.empty()) {
    if (laws->size() != 1)
      return fail("option --start-gains: give one --controller with it (start gains are per law)");
    const bool with_integral = control::hasIntegral(laws->front());
    control::ControllerConfig cfg;
    if (auto s = control::parseGains(a.start_gains, cfg); !s)
      return fail("option --start-gains: " + s.message());
    if (cfg.kp.size() != 1 || cfg.kd.size() != 1 || (with_integral && cfg.ki.size() != 1))
      return fail("option --start-gains: expected scalar kp, kd" +
                  std::string(with_integral ? ", ki" : ""));
    start = {cfg.kp[0], cfg.kd[0], with_integral ? cfg.ki[0] : 0.0};
    have_start = true;
  }

  ident::TuningProblem problem;
  problem.controller_model = &model;
  problem.reference = &*reference;
  problem.duration = a.duration;
  problem.control_period = kControlPeriod;
  problem.path = *path;
  problem.weights.steady_state_error = a.w_ss;
  problem.weights.settling_time = a.w_ts;
  problem.weights.overshoot = a.w_os;
  problem.weights.saturation = a.w_sat;
  problem.weights.overshoot_bound = a.overshoot_bound;
  problem.weights.saturation_bound = a.saturation_bound;

  std::printf(
      "softshape tune: robot %s, controller %s, path %s, target %s (%s), %.3g s, cost = %.3g "
      "|e_ss %%| + %.3g t_s + %.3g OS %% + %.3g saturated %%, constraints OS <= %.3g %%, "
      "saturated <= %.3g %% of the ticks\n",
      model.name.c_str(),
      a.controller.c_str(),
      loop::toString(*path),
      (passive_text.empty() ? target_text : passive_text).c_str(),
      passive_text.empty() ? "actuated" : "passive",
      a.duration,
      a.w_ss,
      a.w_ts,
      a.w_os,
      a.w_sat,
      a.overshoot_bound,
      a.saturation_bound);

  const auto started = std::chrono::steady_clock::now();
  std::vector<TunedLaw> tuned;
  std::vector<std::string> failures;
  for (control::ControlLaw law : *laws) {
    if (laws->size() > 1)
      std::printf("\n== %s (%s)\n", lawLabel(law).c_str(), control::toString(law));
    problem.law = law;
    auto t = tuneLaw(a, problem, *algorithm, have_start ? &start : nullptr);
    if (!t) {
      std::fprintf(stderr, "softshape tune: %s\n", t.error().message.c_str());
      failures.push_back(control::toString(law));
      continue;
    }
    tuned.push_back(std::move(*t));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  int evaluations = 0;
  for (const auto& t : tuned) evaluations += t.evaluations;
  std::printf("\ntuned %zu of %zu controllers in %.1f s (%d evaluations)\n",
              tuned.size(),
              laws->size(),
              wall,
              evaluations);
  if (!failures.empty()) {
    if (!a.out.empty()) std::fprintf(stderr, "softshape tune: %s not written\n", a.out.c_str());
    return kExitFailed;
  }
  if (!a.out.empty()) {
    auto text = tunedSpecYaml(
        a, model, setpoints[0].target, space == control::TargetSpace::kPassive, *path, tuned);
    if (!text) {
      std::fprintf(stderr, "softshape tune: %s\n", text.error().message.c_str());
      return kExitWriteFailed;
    }
    if (auto s = runlog::writeTextFile(a.out, *text); !s) {
      std::fprintf(stderr, "softshape tune: %s\n", s.message().c_str());
      return kExitWriteFailed;
    }
    std::printf(
        "wrote %s (run it: softshape experiment %s --no-plots)\n", a.out.c_str(), a.out.c_str());
  }
  return kExitOk;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

void addTuneCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand(
      "tune", "Tune a controller on the simulated robot (thesis Algorithm 1 and/or NLopt)");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv1_rig, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option("--controller",
                  args->controller,
                  "pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly, a comma-separated list of "
                  "them, or all")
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
                  "stack: sensors → ControlStack → currents with the XH430-W350's limits (current "
                  "limit, stall torque, torque–speed line; the rig's path); torque: the state to "
                  "the controller, τ as a generalised force, no actuator limits")
      ->capture_default_str()
      ->check(oneOf({"torque", "stack"}));
  cmd->add_option("--duration", args->duration, "simulated time per evaluation [s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, experiment::kMaxDuration, "s", true));
  cmd->add_option("--max-evals", args->max_evaluations, "NLopt evaluation budget, ≥ 1")
      ->capture_default_str()
      ->check(integerIn(1));
  cmd->add_option("--bound-factor",
                  args->bound_factor,
                  "NLopt keeps each gain in [start / f, start · f], f > 1")
      ->capture_default_str()
      ->check(numberIn(1.0, kInf, "", true));
  cmd->add_option("--initial-step",
                  args->initial_step,
                  "NLopt's initial step in log-gain (1 = a factor e), > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, kInf, "", true));
  cmd->add_option("--w-ss", args->w_ss, "cost weight per % steady-state error, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--w-ts", args->w_ts, "cost weight per s settling time, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--w-os", args->w_os, "cost weight per % overshoot, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--w-sat",
                  args->w_sat,
                  "cost weight per % of the control intervals with an actuator limit bound, ≥ 0")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--overshoot-bound",
                  args->overshoot_bound,
                  "constraint: overshoot ≤ this [%]; beyond it the cost gets a steep penalty")
      ->capture_default_str()
      ->check(numberIn(0.0));
  cmd->add_option("--saturation-bound",
                  args->saturation_bound,
                  "constraint: an actuator limit binds in ≤ this % of the control intervals")
      ->capture_default_str()
      ->check(numberIn(0.0, 100.0, "%"));
  cmd->add_option("--out",
                  args->out,
                  "write the tuned gains as an SI experiment spec (YAML) for softshape experiment");
  cmd->add_flag("--force", args->force, "replace an existing --out file");
  cmd->add_flag("--verbose,-v", args->verbose, "print every tuning step");
  cmd->callback([args, &exit_code]() { exit_code = runTune(*args); });
}

const SubcommandRegistrar kRegistrar{40, addTuneCommand};

}  // namespace
}  // namespace softshape::cli
