// `softshape simulate`: one closed-loop run on the simulated robot. It is a one-case experiment:
// the flags (or a one-controller experiment spec, --spec) make an experiment spec, which runs
// through the experiment runner (the one closed loop, loop::ClosedLoop, on loop::SimBackend) and
// writes the same log as `softshape experiment` (docs/log-format.md).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <memory>

#include "softshape/control/controller.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/sim/integrator.hpp"
#ifdef SOFTSHAPE_HAVE_VIEWER
#include "softshape/viewer/viewer.hpp"
#endif

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

namespace ex = experiment;

struct SimulateArgs {
  std::string robot{"sv2"};
  std::string controller{"pidplus"};
  std::string gains{"kp=10,kd=1,ki=5"};
  std::string target;
  std::string passive_target;
  std::string integrator{sim::integratorName(sim::kDefaultIntegrator)};
  std::string out;
  bool force{false};
  bool viewer{false};  ///< --viewer: also write the run's page beside the log
  std::string spec;
  std::string path{"stack"};
  double duration{10.0};
  double rate{100.0};
  double rtol{1e-5};  ///< relative tolerance of the integrator [-]
  double sensor_noise{0.0};
  bool ideal_actuator{false};
  std::uint64_t seed{1};
};

int fail(const std::string& message, int status = kExitUsage) {
  std::fprintf(stderr, "softshape simulate: %s\n", message.c_str());
  return status;
}

constexpr double kMinRtol = 1e-12;
constexpr double kMaxRtol = 1e-1;

/// The one-case experiment the flags describe.
Expected<ex::ExperimentSpec> specFromFlags(const SimulateArgs& a, const Model& model) {
  ex::ExperimentSpec spec;
  spec.id = "simulate";
  spec.title = "softshape simulate";
  spec.robot = a.robot;
  spec.source = "command line";
  auto law = control::parseControlLaw(a.controller);
  if (!law) return Error{"option --controller: " + law.error().message};
  control::ControllerConfig gains;
  if (Status st = control::parseGains(a.gains, gains); !st)
    return Error{"option --gains: " + st.message()};
  ex::ControllerSpec c;
  c.label = a.controller;
  c.law = a.controller;
  c.kp = gains.kp;
  c.kd = gains.kd;
  c.ki = control::hasIntegral(*law) ? gains.ki : VectorX();
  c.p = gains.p;
  spec.controllers.push_back(c);
  ex::SetpointSpec sp;
  if (!a.passive_target.empty()) {
    auto t = parseVector("--passive-target", a.passive_target, model.numUnactuated());
    if (!t) return t.error();
    sp.target = *t;
    spec.target_coordinates = ex::TargetCoordinates::kPassive;
  } else {
    if (a.target.empty()) return Error{"give --target (actuated q̄_a) or --passive-target (q̄_u)"};
    auto t = parseVector("--target", a.target, model.numActuated());
    if (!t) return t.error();
    sp.target = *t;
  }
  spec.reference.push_back(sp);
  spec.duration = a.duration;
  spec.control_rate = a.rate;
  spec.integrator = a.integrator;
  spec.rtol = a.rtol;
  spec.seed = a.seed;
  spec.noise.angle_std = a.sensor_noise;
  spec.ideal_actuator = a.ideal_actuator;
  auto path = loop::controlPathFromName(a.path);
  if (!path) return Error{"option --path: " + path.error().message};
  spec.control_path = *path;
  return spec;
}

int runSimulate(const SimulateArgs& a, const CLI::App& cmd) {
  const auto given = [&cmd](const char* flag) { return cmd.count(flag) > 0; };
  if (!(a.rtol >= kMinRtol && a.rtol <= kMaxRtol))
    return fail(fmt::format("option --rtol: value {}: expected a relative tolerance in {:g}..{:g}",
                            a.rtol,
                            kMinRtol,
                            kMaxRtol));
  if (!a.out.empty())
    if (auto s = checkOutputFile("--out", a.out, a.force); !s) return fail(s.message());
#ifdef SOFTSHAPE_HAVE_VIEWER
  if (a.viewer && a.out.empty())
    return fail("option --viewer: needs --out run.csv (the page goes beside it)");
  if (a.viewer) {
    if (auto s = viewer::checkAvailable(); !s) return fail("option --viewer: " + s.message());
    if (auto s = checkOutputFile("--viewer", viewer::defaultRunPagePath(a.out), a.force); !s)
      return fail(s.message());
  }
#endif
  if (!sim::integratorFromName(a.integrator))
    return fail("option --integrator: value '" + a.integrator + "': expected " +
                std::string(sim::integratorNameList()));

  ex::ExperimentSpec spec;
  std::string robot = a.robot;
  if (!a.spec.empty()) {
    // A spec file describes the whole case; flags that would change it are explicit overrides.
    for (const char* flag : {"--controller",
                             "--gains",
                             "--target",
                             "--passive-target",
                             "--rate",
                             "--sensor-noise",
                             "--ideal-actuator"}) {
      if (given(flag))
        return fail(fmt::format(
            "option {}: the spec file {} sets it: edit the spec instead", flag, a.spec));
    }
    auto parsed = ex::parseExperimentFile(a.spec);
    if (!parsed) return fail(parsed.error().message);
    spec = std::move(*parsed);
    if (ex::expandCases(spec).size() != 1)
      return fail(
          fmt::format("{}: {} cases: expected a spec with one controller and no sweep "
                      "(use `softshape experiment` for campaigns)",
                      a.spec,
                      ex::expandCases(spec).size()));
    if (given("--robot")) {
      std::printf("softshape simulate: --robot %s overrides the spec's robot %s\n",
                  a.robot.c_str(),
                  spec.robot.c_str());
    } else {
      robot = spec.robot;
    }
    const auto override_note = [&](const char* flag, const std::string& was) {
      std::printf("softshape simulate: %s overrides the spec's value %s\n", flag, was.c_str());
    };
    if (given("--duration")) {
      override_note("--duration", fmt::format("{} s", spec.duration));
      spec.duration = a.duration;
    }
    if (given("--integrator")) {
      override_note("--integrator", spec.integrator);
      spec.integrator = a.integrator;
    }
    if (given("--rtol")) {
      override_note("--rtol", fmt::format("{}", spec.rtol));
      spec.rtol = a.rtol;
    }
    if (given("--seed")) {
      override_note("--seed", fmt::format("{}", spec.seed));
      spec.seed = a.seed;
    }
    if (given("--path")) {
      auto path = loop::controlPathFromName(a.path);
      if (!path) return fail("option --path: " + path.error().message);
      override_note("--path", loop::toString(spec.control_path));
      spec.control_path = *path;
    }
  }
  auto model_or = loadModel(robot);
  if (!model_or) return fail(model_or.error().message);
  const Model& model = *model_or;
  if (a.spec.empty()) {
    auto s = specFromFlags(a, model);
    if (!s) return fail(s.error().message);
    spec = std::move(*s);
  }
  spec.robot = robot;
  if (!a.spec.empty())
    if (auto s = ex::checkSpecForModel(spec, model); !s) return fail(s.message());

  const std::vector<ex::CaseSpec> cases = ex::expandCases(spec);
  const ex::CaseResult r = ex::runCase(model, spec, cases.front());
  if (r.status == ex::CaseStatus::kSetupError && r.log.rows == 0) return fail(r.message);

  std::printf(
      "softshape simulate: robot %s, controller %s, path %s, %s (rtol %g), %.3g s at %.4g Hz, "
      "%d ticks\n",
      model.name.c_str(),
      r.spec.controller.label.c_str(),
      loop::toString(spec.control_path),
      spec.integrator.c_str(),
      spec.rtol,
      spec.duration,
      spec.control_rate,
      r.log.rows);
  // Summary from the runner's metrics (the same ones `experiment` tabulates).
  if (!r.steps.empty()) {
    std::printf(
        "  %-8s %12s %12s %14s %12s\n", "coord", "target", "final", "settling [s]", "overshoot %");
    const auto& last = r.steps.back();
    const int last_row = r.log.rows - 1;
    for (int k = 0; k < model.nq; ++k) {
      const ex::StepMetrics& m = last.coordinates[static_cast<std::size_t>(k)];
      const int col = r.log.column("q_" + runlog::sanitizeName(model.coordinateName(k)));
      std::printf("  %-8s %12.6g %12.6g %14s %12.4g\n",
                  model.coordinateName(k).c_str(),
                  m.target,
                  r.log.at(last_row, col),
                  m.settled ? fmt::format("{:.3f}", m.settling_time).c_str() : "not settled",
                  m.zero_step ? 0.0 : m.overshoot);
    }
  }
  if (r.loop.unusable_ticks > 0)
    std::printf("  warning: %ld ticks with unusable controller output\n", r.loop.unusable_ticks);
  if (r.loop.degraded_ticks > 0)
    std::printf(
        "  note: %ld ticks reported a degraded stage (δL demand saturated, current clamped, stale "
        "IMU)\n",
        r.loop.degraded_ticks);
  if (r.saturation && r.saturation->any())
    std::printf(
        "  note: actuator limits bound in %ld ticks (current limit), %ld (stall torque), %ld "
        "(torque-speed line) of %lld\n",
        r.saturation->current,
        r.saturation->tension,
        r.saturation->speed,
        static_cast<long long>(r.loop.ticks));
  if (r.loop.workspace_exit_time)
    std::printf("  warning: the robot left its workspace limits at t = %.3f s (%s)\n",
                *r.loop.workspace_exit_time,
                model.coordinateName(r.loop.workspace_exit_coordinate).c_str());
  if (!r.ok()) std::fprintf(stderr, "softshape simulate: %s (log kept)\n", r.message.c_str());

  if (!a.out.empty()) {
    if (Status st = runlog::writeLog(a.out, r.log, ex::caseMetadata(model, spec, r.spec)); !st)
      return fail("option --out: " + st.message(), kExitWriteFailed);
    std::printf("  log written to %s (metadata in %s)\n",
                a.out.c_str(),
                runlog::sidecarPath(a.out).c_str());
#ifdef SOFTSHAPE_HAVE_VIEWER
    if (a.viewer) {
      auto page = viewer::writeRunPage(a.out, viewer::defaultRunPagePath(a.out));
      if (!page) return fail("option --viewer: " + page.error().message, kExitWriteFailed);
      std::printf("  viewer written to %s (open it in a browser)\n", page->path.c_str());
    }
#endif
  }
  return r.ok() && !r.loop.workspace_exit_time ? 0 : 1;
}

void addSimulateCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "One closed-loop run on the simulated robot");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv1_rig, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option(
         "--controller", args->controller, "pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly")
      ->capture_default_str();
  cmd->add_option("--gains", args->gains, "kp=..,kd=..,ki=..[,p=2]")->capture_default_str();
  cmd->add_option("--target", args->target, "actuated target q̄_a, comma separated (rad, rad, m)");
  cmd->add_option(
      "--passive-target", args->passive_target, "passive target q̄_u (rad), e.g. 0.3,0 for SV2");
  cmd->add_option("--duration", args->duration, "simulated time [s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, ex::kMaxDuration, "s", true));
  cmd->add_option("--rate", args->rate, "control rate [Hz] (zero-order hold)")
      ->capture_default_str()
      ->check(numberIn(1.0, 10000.0, "Hz"));
  cmd->add_option("--integrator", args->integrator, std::string(sim::integratorNameList()))
      ->capture_default_str();
  cmd->add_option("--rtol",
                  args->rtol,
                  "relative tolerance of the error-controlled integrators (rosenbrock, sdirk, "
                  "cvode); atol = 1e-3 rtol")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "run log (CSV, metadata in <out>.json)");
  cmd->add_option("--spec", args->spec, "experiment spec YAML with one controller (one case)");
  cmd->add_option("--path",
                  args->path,
                  "stack: sensors → ControlStack → currents (the rig's path); torque: the state to "
                  "the controller, τ as a generalised force")
      ->capture_default_str()
      ->check(oneOf({"torque", "stack"}));
  cmd->add_option("--sensor-noise",
                  args->sensor_noise,
                  "white noise on what the controller sees [rad] (IMU orientation on the stack "
                  "path, Δx, Δy on the torque path)")
      ->check(numberIn(0.0, 1.0, "rad"));
  cmd->add_flag("--ideal-actuator",
                args->ideal_actuator,
                "stack path: no stall-torque cap and no torque-speed line (the default is the real "
                "XH430-W350 at 12 V, docs/actuators.md)");
  cmd->add_flag("--force", args->force, "replace an existing --out log (and --viewer page)");
#ifdef SOFTSHAPE_HAVE_VIEWER
  cmd->add_flag("--viewer",
                args->viewer,
                "also write the interactive viewer of the run beside the log (run.csv → run.html)");
#endif
  cmd->add_option("--seed", args->seed, "seed of the sensor models (< 2^53)")
      ->capture_default_str()
      ->check(integerIn(0, static_cast<long long>(runlog::kMaxSeed), "(53 bits)"));
  cmd->callback([args, cmd, &exit_code]() { exit_code = runSimulate(*args, *cmd); });
}

const SubcommandRegistrar kRegistrar{20, addSimulateCommand};
}  // namespace

}  // namespace softshape::cli
