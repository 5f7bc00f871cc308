// `softshape simulate`: one closed-loop run on the simulated robot (digital twin) → log and
// summary.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include <yaml-cpp/yaml.h>

#include "softshape/control/control_stack.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/experiment/metrics.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/sensors.hpp"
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
  std::string integrator{sim::integratorName(sim::kDefaultIntegrator)};
  std::string out;
  std::string config;
  std::string path{"stack"};
  double duration{10.0};
  double rate{100.0};
  double rtol{sim::IntegratorOptions{}.rtol};  ///< relative tolerance of the integrator [-]
  bool sensor_noise{false};
  bool speed_limit{false};
  std::uint64_t seed{1};
};

// Reads controller/gains/target/passive_target/duration/rate from a YAML run file; command-line
// flags given explicitly win (they are applied after this).
Status applyConfigFile(const std::string& path, SimulateArgs& a) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return Error{path + ": " + e.what()};
  }
  if (!root.IsMap()) return Error{path + ": expected a map of run settings"};
  auto join = [](const YAML::Node& n) {
    if (!n.IsSequence()) return n.as<std::string>();
    std::string out;
    for (std::size_t i = 0; i < n.size(); ++i) out += (i ? "," : "") + n[i].as<std::string>();
    return out;
  };
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    try {
      if (key == "robot")
        a.robot = v.as<std::string>();
      else if (key == "controller")
        a.controller = v.as<std::string>();
      else if (key == "gains") {
        if (v.IsMap()) {
          std::string g;
          for (const auto& gv : v)
            g += (g.empty() ? "" : ",") + gv.first.as<std::string>() + "=" +
                 gv.second.as<std::string>();
          a.gains = g;
        } else {
          a.gains = v.as<std::string>();
        }
      } else if (key == "target")
        a.target = join(v);
      else if (key == "passive_target")
        a.passive_target = join(v);
      else if (key == "duration")
        a.duration = v.as<double>();
      else if (key == "rate")
        a.rate = v.as<double>();
      else if (key == "integrator")
        a.integrator = v.as<std::string>();
      else if (key == "rtol")
        a.rtol = v.as<double>();
      else if (key == "seed")
        a.seed = v.as<std::uint64_t>();
      else
        return Error{path + ":" + std::to_string(kv.first.Mark().line + 1) + ": unknown key '" +
                     key +
                     "': expected robot, controller, gains, target, passive_target, duration [s], "
                     "rate [Hz], "
                     "integrator, rtol or seed"};
    } catch (const YAML::Exception& e) {
      return Error{path + ":" + std::to_string(v.Mark().line + 1) + ": field '" + key +
                   "': " + e.what()};
    }
  }
  return Status::ok();
}

int fail(const std::string& message) {
  std::fprintf(stderr, "softshape simulate: %s\n", message.c_str());
  return 2;
}

// Accepted integrator tolerances; atol follows rtol (the defaults 1e-5 and 1e-8: q of order 1e-3
// rad or m near the straight pose keeps a relative test).
constexpr double kMinRtol = 1e-12;
constexpr double kMaxRtol = 1e-1;
constexpr double kAtolPerRtol = 1e-3;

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
  if (!(a.rtol >= kMinRtol && a.rtol <= kMaxRtol))
    return fail(fmt::format("option --rtol: value {}: expected a relative tolerance in {:g}..{:g}",
                            a.rtol,
                            kMinRtol,
                            kMaxRtol));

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

  const auto parsed_kind = sim::integratorFromName(a.integrator);
  if (!parsed_kind)
    return fail("option --integrator: value '" + a.integrator + "': expected " +
                std::string(sim::integratorNameList()));
  const sim::IntegratorKind kind = *parsed_kind;

  if (a.path != "stack" && a.path != "direct")
    return fail("option --path: value '" + a.path + "': expected stack or direct");
  sim::PlantOptions plant_options;
  plant_options.speed_limit = a.speed_limit;
  sim::Plant plant(model, plant_options);
  sim::IntegratorOptions integrator_options;
  integrator_options.rtol = a.rtol;
  integrator_options.atol = kAtolPerRtol * a.rtol;
  auto integrator = sim::makeIntegrator(kind, plant.stateSize(), integrator_options);
  sim::ZeroOrderHoldLoop loop(plant, *integrator, {a.duration, 1.0 / a.rate});
  const double dt = 1.0 / a.rate;
  const int nq = model.nq;
  int unusable_ticks = 0;
  int degraded_ticks = 0;
  sim::LoopResult result;

  if (a.path == "direct") {
    // Ideal path: true state to the controller, τ_a applied as a generalised force.
    Data data(model);
    control::ControllerState state(model);
    VectorX tau_a(model.numActuated());
    result = loop.run(sim::State::Zero(2 * nq), [&](double t, const sim::State& x, sim::Input& u) {
      const auto status = control::compute(
          model, data, *params, state, x.head(nq), x.tail(nq), reference->actuatedAt(t), dt, tau_a);
      if (!control::isUsable(status)) {
        ++unusable_ticks;
        tau_a.setZero();
      }
      if (u.tau.size() != nq) u.tau = VectorX::Zero(nq);
      control::scatterActuated(model, tau_a, u.tau);
      return true;
    });
  } else {
    // The rig's path: IMU quaternions and motor encoders → ControlStack (estimation, controller,
    // tendon allocation, goal currents in LSB) → motor current model → tendon tensions.
    control::ControlStackOptions stack_options;
    stack_options.period = dt;
    auto stack_or = control::ControlStack::create(model, *params, *reference, stack_options);
    if (!stack_or) return fail(stack_or.error().message);
    control::ControlStack& stack = *stack_or;
    if (auto st = stack.estimator().encoders().calibrate(
            VectorX::Zero(stack.estimator().encoders().numMotors()));
        !st.isOk())
      return fail(st.message());
    SensorMeasurement m = stack.makeMeasurement();
    control::ControlOutput out = stack.makeOutput();
    Data sensor_data(model);
    std::vector<sim::ImuModel> imus;
    sim::ImuModelOptions imu_options;
    if (!a.sensor_noise) imu_options = sim::ImuModelOptions{0.0, 0.0, 0.0, 100.0};
    for (std::size_t i = 0; i < model.imus.size(); ++i) imus.emplace_back(imu_options, a.seed + i);
    const sim::EncoderModel encoder;
    VectorX motor_angles(stack.estimator().encoders().numMotors());
    result = loop.run(sim::State::Zero(2 * nq), [&](double t, const sim::State& x, sim::Input& u) {
      const auto q = x.head(nq);
      for (std::size_t i = 0; i < imus.size(); ++i) {
        const auto& imu = model.imus[i];
        const Quaternion truth =
            sim::segmentTipOrientation(model, sensor_data, q, imu.segment) * imu.mount;
        const Quaternion& reading = imus[i].measure(t, truth);
        m.imu_quaternions.col(static_cast<Index>(i)) =
            Eigen::Vector4d(reading.w(), reading.x(), reading.y(), reading.z());
        m.imu_time[static_cast<Index>(i)] =
            std::floor(t * imu_options.rate + 1e-9) / imu_options.rate;
      }
      stack.estimator().encoders().motorAnglesFromConfiguration(q, motor_angles);
      for (Index k = 0; k < motor_angles.size(); ++k)
        m.motor_angles[k] = encoder.measure(motor_angles[k]);
      m.time = t;
      const auto status = stack.tick(m, out);
      if (status == control::TickStatus::kUnusable) ++unusable_ticks;
      if (status == control::TickStatus::kDegraded) ++degraded_ticks;
      u.mode = sim::TensionCommand::kCurrent;
      if (u.current_a.size() != model.numMotors()) u.current_a = VectorX::Zero(model.numMotors());
      for (int k = 0; k < model.numMotors(); ++k)
        u.current_a[k] = currentLsbToDeviceCurrent(model.motors[static_cast<std::size_t>(k)],
                                                   out.current_lsb[k]);
      return true;
    });
  }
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
    meta.seed = a.seed;
    nlohmann::json extra;
    extra["controller"] = a.controller;
    extra["gains"] = a.gains;
    extra["rate_hz"] = a.rate;
    extra["rtol"] = a.rtol;
    extra["atol"] = integrator_options.atol;
    extra["path"] = a.path;
    extra["sensor_noise"] = a.sensor_noise;
    extra["speed_limit"] = a.speed_limit;
    meta.extra_json = extra.dump();
    sim::writeLogCsv(file, log, meta);
  }

  // Summary: per coordinate of the full reference q̄, final error and settling time (2 % band).
  std::vector<double> times(static_cast<std::size_t>(log.rows));
  for (int r = 0; r < log.rows; ++r) times[static_cast<std::size_t>(r)] = log.at(r, 0);
  const VectorX& q_bar = reference->full(0);
  std::printf(
      "softshape simulate: robot %s, controller %s (%s), %s (rtol %g), %.3g s at %.4g Hz, %d "
      "ticks\n",
      model.name.c_str(),
      a.controller.c_str(),
      a.gains.c_str(),
      std::string(sim::integratorName(kind)).c_str(),
      a.rtol,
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
    opt.band_floor = !model.isAngle(k) ? 1e-5 : 1e-4;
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
  if (degraded_ticks > 0) {
    std::printf(
        "  note: %d ticks reported a degraded stage (δL demand saturated, current clamped, stale "
        "IMU)\n",
        degraded_ticks);
  }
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
  cmd->add_option("--integrator", args->integrator, std::string(sim::integratorNameList()))
      ->capture_default_str();
  cmd->add_option("--rtol",
                  args->rtol,
                  "relative tolerance of the error-controlled integrators (rosenbrock, sdirk, "
                  "cvode); atol = 1e-3 rtol")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "CSV log with a JSON metadata header");
  cmd->add_option("--path",
                  args->path,
                  "stack: sensors → ControlStack → currents (the rig's path); direct: true state, "
                  "τ as force")
      ->capture_default_str();
  cmd->add_flag("--sensor-noise", args->sensor_noise, "IMU noise, bias and drift (seeded)");
  cmd->add_flag("--speed-limit", args->speed_limit, "motor speed limit bounds tendon speed");
  cmd->add_option("--seed", args->seed, "seed of the sensor models")->capture_default_str();
  cmd->add_option("--config", args->config, "YAML run file (controller, gains, target, …)");
  cmd->callback([args, cmd, &exit_code]() {
    SimulateArgs a = *args;
    if (!a.config.empty()) {
      SimulateArgs from_file = a;
      if (const Status st = applyConfigFile(a.config, from_file); !st.isOk()) {
        exit_code = fail(st.message());
        return;
      }
      // explicit flags override the file
      const auto keep = [&](const char* flag) { return cmd->count(flag) > 0; };
      if (!keep("--robot")) a.robot = from_file.robot;
      if (!keep("--controller")) a.controller = from_file.controller;
      if (!keep("--gains")) a.gains = from_file.gains;
      if (!keep("--target")) a.target = from_file.target;
      if (!keep("--passive-target")) a.passive_target = from_file.passive_target;
      if (!keep("--duration")) a.duration = from_file.duration;
      if (!keep("--rate")) a.rate = from_file.rate;
      if (!keep("--integrator")) a.integrator = from_file.integrator;
      if (!keep("--rtol")) a.rtol = from_file.rtol;
      if (!keep("--seed")) a.seed = from_file.seed;
    }
    exit_code = runSimulate(a);
  });
}

const SubcommandRegistrar kRegistrar{20, addSimulateCommand};
}  // namespace

}  // namespace softshape::cli
