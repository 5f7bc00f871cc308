// `softshape simulate`: one closed-loop run on the simulated robot (digital twin) → log and
// summary.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/experiment/metrics.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/zoh_loop.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct SimulateArgs {
  std::string robot{"sv1"};
  std::string controller{"pidplus"};
  std::string gains{"kp=15,kd=0.5,ki=10"};
  std::string target;
  std::string passive_target;
  std::string integrator{"sdirk"};
  std::string out;
  double duration{10.0};
  double rate{100.0};
};

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape simulate: %s\n", message.c_str());
  return 2;
}

int runSimulate(const SimulateArgs& a) {
  auto model_or = loadModel(a.robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;
  auto params = control::makeController(model, a.controller, a.gains);
  if (!params) return fail(params.error().message);
  if (!(a.duration > 0.0) || !std::isfinite(a.duration))
    return fail(fmt::format("option --duration: value {} s: expected > 0 s", a.duration));
  if (!(a.rate >= 1.0 && a.rate <= 10000.0))
    return fail(fmt::format("option --rate: value {} Hz: expected 1..10000 Hz", a.rate));

  // Reference: actuated target q̄_a, or a passive target q̄_u through the underactuated solver.
  std::vector<control::Setpoint> setpoints(1);
  control::TargetSpace space = control::TargetSpace::kActuated;
  if (!a.passive_target.empty()) {
    auto t = parseVector("--passive-target", a.passive_target, model.numUnactuated());
    if (!t) return fail(t.error().message);
    setpoints[0].target = *t;
    space = control::TargetSpace::kPassive;
  } else {
    if (a.target.empty()) return fail("give --target (actuated q̄_a) or --passive-target (q̄_u)");
    auto t = parseVector("--target", a.target, model.numActuated());
    if (!t) return fail(t.error().message);
    setpoints[0].target = *t;
  }
  setpoints[0].hold_time = a.duration;
  auto reference = control::SetpointReference::create(model, setpoints, space);
  if (!reference) return fail(reference.error().message);

  sim::IntegratorKind kind = sim::IntegratorKind::kSdirk;
  if (a.integrator == "cvode")
    kind = sim::IntegratorKind::kCvode;
  else if (a.integrator == "rk4")
    kind = sim::IntegratorKind::kRk4;
  else if (a.integrator == "implicit-euler")
    kind = sim::IntegratorKind::kImplicitEuler;
  else if (a.integrator != "sdirk")
    return fail("option --integrator: value '" + a.integrator +
                "': expected sdirk, cvode, rk4 or implicit-euler");

  sim::Plant plant(model);
  auto integrator = sim::makeIntegrator(kind, plant.stateSize());
  sim::ZeroOrderHoldLoop loop(plant, *integrator, {a.duration, 1.0 / a.rate});
  Data data(model);
  control::ControllerState state(model);
  VectorX tau_a(model.numActuated());
  const double dt = 1.0 / a.rate;
  const int nq = model.nq;
  int unusable_ticks = 0;
  const auto result =
      loop.run(sim::State::Zero(2 * nq), [&](double t, const sim::State& x, sim::Input& u) {
        const auto q = x.head(nq);
        const auto v = x.tail(nq);
        const auto status = control::compute(
            model, data, *params, state, q, v, reference->actuatedAt(t), dt, tau_a);
        if (!control::isUsable(status)) {
          ++unusable_ticks;
          tau_a.setZero();
        }
        if (u.tau.size() != nq) u.tau = VectorX::Zero(nq);
        control::scatterActuated(model, tau_a, u.tau);
        return true;
      });
  if (result.status == sim::LoopStatus::kIntegratorFailure) {
    std::fprintf(stderr,
                 "softshape simulate: integrator failure at t = %.4f s (log kept)\n",
                 result.end_time);
  }

  const sim::TickLog& log = loop.log();
  if (!a.out.empty()) {
    std::ofstream file(a.out);
    if (!file) return fail("option --out: cannot write '" + a.out + "'");
    sim::LogMetadata meta;
    meta.robot = model.name;
    meta.integrator = std::string(sim::integratorName(kind));
    nlohmann::json extra;
    extra["controller"] = a.controller;
    extra["gains"] = a.gains;
    extra["rate_hz"] = a.rate;
    meta.extra_json = extra.dump();
    sim::writeLogCsv(file, log, meta);
  }

  // Summary: per coordinate of the full reference q̄, final error and settling time (2 % band).
  std::vector<double> times(static_cast<std::size_t>(log.rows));
  for (int r = 0; r < log.rows; ++r) times[static_cast<std::size_t>(r)] = log.at(r, 0);
  const VectorX& q_bar = reference->full(0);
  std::printf("softshape simulate: robot %s, controller %s (%s), %s, %.3g s at %.4g Hz, %d ticks\n",
              model.name.c_str(),
              a.controller.c_str(),
              a.gains.c_str(),
              std::string(sim::integratorName(kind)).c_str(),
              a.duration,
              a.rate,
              log.rows);
  std::printf(
      "  %-8s %12s %12s %14s %12s\n", "coord", "target", "final", "settling [s]", "overshoot %");
  for (int k = 0; k < nq; ++k) {
    const int col = log.column(model.coordinateName(k));
    std::vector<double> values(static_cast<std::size_t>(log.rows));
    for (int r = 0; r < log.rows; ++r)
      values[static_cast<std::size_t>(r)] = log.at(r, col >= 0 ? col : 1 + k);
    experiment::StepResponseOptions opt;
    opt.band_floor = model.coordinate_kind[static_cast<std::size_t>(k)] == 2 ? 1e-5 : 1e-4;
    opt.zero_step_threshold = opt.band_floor;
    auto m = experiment::computeStepMetrics(times, values, {0.0, q_bar[k], 0.0}, opt);
    const double final_value = values.back();
    if (!m) {
      std::printf("  %-8s %12.6g %12.6g %14s %12s\n",
                  model.coordinateName(k).c_str(),
                  q_bar[k],
                  final_value,
                  "-",
                  "-");
      continue;
    }
    std::printf("  %-8s %12.6g %12.6g %14s %12.4g\n",
                model.coordinateName(k).c_str(),
                q_bar[k],
                final_value,
                m->settled ? fmt::format("{:.3f}", m->settling_time).c_str() : "not settled",
                m->zero_step ? 0.0 : m->overshoot);
  }
  if (unusable_ticks > 0)
    std::printf("  warning: %d ticks with unusable controller output\n", unusable_ticks);
  if (!a.out.empty()) std::printf("  log written to %s\n", a.out.c_str());
  return result.status == sim::LoopStatus::kIntegratorFailure ? 1 : 0;
}

}  // namespace

namespace {
void addSimulateCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "One closed-loop run on the simulated robot");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option(
         "--controller", args->controller, "pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly")
      ->capture_default_str();
  cmd->add_option("--gains", args->gains, "kp=..,kd=..,ki=..[,p=2]")->capture_default_str();
  cmd->add_option("--target", args->target, "actuated target q̄_a, comma separated (rad, rad, m)");
  cmd->add_option(
      "--passive-target", args->passive_target, "passive target q̄_u (rad), e.g. 0.3,0 for SV2");
  cmd->add_option("--duration", args->duration, "simulated time [s]")->capture_default_str();
  cmd->add_option("--rate", args->rate, "control rate [Hz] (zero-order hold)")
      ->capture_default_str();
  cmd->add_option("--integrator", args->integrator, "sdirk (default), cvode, rk4, implicit-euler")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "CSV log with a JSON metadata header");
  cmd->callback([args, &exit_code]() { exit_code = runSimulate(*args); });
}

const SubcommandRegistrar kRegistrar{20, addSimulateCommand};
}  // namespace

}  // namespace softshape::cli
