// `softshape run`: the closed loop on the rig (--devices rig.yaml) or on the emulated rig
// (--virtual: the emulators in-process, the full stack through real pseudo-terminals and drivers).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/rig/rig_config.hpp"
#include "softshape/rig/rig_runner.hpp"
#include "softshape/rig/rig_start.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/twin/device_faults.hpp"
#include "softshape/twin/emulated_rig.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct RunArgs {
  std::string robot{"sv2"};
  std::string controller{"pidplus"};
  std::string gains;  ///< empty: the thesis's hardware gains of the controller (hardwareGains)
  std::string target;
  std::string passive_target;
  double duration{20.0};
  std::string devices;
  bool virtual_rig{false};
  double rate{0.0};  ///< 0 when --rate is absent: rig.yaml's loop.rate
  std::uint32_t virtual_baud{4'000'000};
  std::vector<std::string> faults;  ///< --virtual only: the emulators' faults
  double usb_latency_ms{0.0};       ///< --virtual only
  double imu_latency_ms{0.0};       ///< --virtual only
  std::optional<double> reply_timeout_ms;
  std::optional<double> imu_timeout_ms;
  std::optional<int> sched_fifo_priority;
  bool imu_threads{false};
  std::string out{"run_log.csv"};
  bool force{false};
};

int failRun(const std::string& message, int code = 2) {
  std::fprintf(stderr, "softshape run: %s\n", message.c_str());
  return code;
}

/// The gains the thesis tuned on the real rig (Table VI for SV1, Table VII for SV2), per
/// controller; empty when the thesis has none for this robot. Simulation gains (Tables IV/V) are
/// 5–80× larger and are never the default on devices.
std::string hardwareGains(const std::string& robot, const std::string& controller) {
  struct Row {
    const char* robot;
    const char* controller;
    const char* gains;
  };
  static const Row kRows[] = {
      {"sv1", "pd", "kp=9.5,kd=0.6"},
      {"sv1", "pid", "kp=4.8,kd=0.3,ki=0.9"},
      {"sv1", "pdplus", "kp=1.5,kd=0.6"},
      {"sv1", "pidplus", "kp=0.56,kd=0.4,ki=0.2"},
      {"sv1", "psatid-tanh", "kp=0.75,kd=0.4,ki=0.2"},
      {"sv1", "psatid-poly", "kp=0.75,kd=0.4,ki=0.3,p=2"},
      {"sv2", "pd", "kp=2.4,kd=0.5"},
      {"sv2", "pid", "kp=2.15,kd=0.5,ki=0.2"},
      {"sv2", "pdplus", "kp=0.57,kd=0.1"},
      {"sv2", "pidplus", "kp=0.7,kd=0.2,ki=0.2"},
      {"sv2", "psatid-tanh", "kp=1.1,kd=0.3,ki=0.5"},
      {"sv2", "psatid-poly", "kp=0.55,kd=0.2,ki=0.5,p=2"},
  };
  // sv1_rig is SV1 with its rig-fitted stiffness: the same rig, the same hardware gains.
  const std::string rig = robot == "sv1_rig" ? "sv1" : robot;
  for (const Row& r : kRows)
    if (rig == r.robot && controller == r.controller) return r.gains;
  return {};
}

/// Exit statuses of `softshape run` (docs/rig.md "Exit status").
constexpr int kExitCompleted = 0;
constexpr int kExitFault = 1;
constexpr int kExitInterrupted = 3;
constexpr int kExitLogIncomplete = 4;

constexpr const char* kExitStatusHelp =
    "Exit status: 0 the run completed (duration reached, ramped down, torque off, complete log);\n"
    "1 a fault stopped the run (device, safety supervisor, controller) or torque off was not\n"
    "  confirmed; also a rig that does not start;\n"
    "2 bad input (options, robot or rig file, an --out that cannot be written), before any\n"
    "  device is touched;\n"
    "3 interrupted by SIGINT or SIGTERM (ramped down, torque off, complete log);\n"
    "4 the log is incomplete: writing it failed (the run was ramped down and stopped) or records\n"
    "  were dropped.";

int runExitStatus(const rig::RunReport& report) {
  const bool device_fault =
      report.fault != rig::RigFault::kNone && report.fault != rig::RigFault::kLogWrite;
  if (device_fault || !report.torque_off_confirmed) return kExitFault;
  if (!report.log_complete) return kExitLogIncomplete;
  if (report.fault != rig::RigFault::kNone || !report.fault_message.empty()) return kExitFault;
  if (report.signal != 0) return kExitInterrupted;
  return kExitCompleted;
}

int runRun(RunArgs a) {
  if (a.gains.empty()) {
    a.gains = hardwareGains(a.robot, a.controller);
    if (a.gains.empty())
      return failRun("option --gains: required for robot '" + a.robot +
                     "' (the thesis's hardware gains exist for sv1, sv1_rig and sv2 only)");
    std::printf("softshape run: gains %s (the thesis's hardware gains, Table %s)\n",
                a.gains.c_str(),
                a.robot == "sv2" ? "VII" : "VI");
  }
  auto model_or = loadModel(a.robot);
  if (!model_or) return failRun(model_or.error().message);
  const Model& model = *model_or;
  if (a.virtual_rig == !a.devices.empty())
    return failRun("give exactly one of --devices rig.yaml or --virtual");
  auto params = control::makeController(model, a.controller, a.gains);
  if (!params) return failRun(params.error().message);
  std::vector<control::Setpoint> setpoints(1);
  control::TargetSpace space = control::TargetSpace::kActuated;
  if (!a.passive_target.empty()) {
    auto t = parseVector("--passive-target", a.passive_target, model.numUnactuated());
    if (!t) return failRun(t.error().message);
    setpoints[0].target = *t;
    space = control::TargetSpace::kPassive;
  } else {
    if (a.target.empty()) return failRun("give --target (actuated q̄_a) or --passive-target (q̄_u)");
    auto t = parseVector("--target", a.target, model.numActuated());
    if (!t) return failRun(t.error().message);
    setpoints[0].target = *t;
  }
  setpoints[0].hold_time = a.duration;
  auto reference = control::SetpointReference::create(model, setpoints, space);
  if (!reference) return failRun(reference.error().message);

  // An --out that cannot be written is bad input, found before any device is touched.
  if (!a.out.empty()) {
    // An earlier run's record is never replaced silently (--force replaces it).
    if (Status s = checkOutputFile("--out", a.out, a.force); !s) return failRun(s.message());
    if (Status s = rig::checkLogPath(a.out); !s) return failRun("option --out: " + s.message());
    if (Status s = rig::checkLogPath(runlog::sidecarPath(a.out)); !s)
      return failRun("option --out: metadata: " + s.message());
  }

  if (!a.virtual_rig && (!a.faults.empty() || a.usb_latency_ms > 0.0 || a.imu_latency_ms > 0.0))
    return failRun("options --faults, --usb-latency-ms and --imu-latency-ms: need --virtual");
  const auto faults = twin::parseDeviceFaults(a.faults);
  if (!faults) return failRun(faults.error().message);

  SteadyClock clock;
  rig::RigStartFailure failure{};
  const auto startFailed = [&failure](const std::string& message) {
    return failRun(message, failure == rig::RigStartFailure::kDevices ? 1 : 2);
  };
  std::optional<twin::EmulatedRig> emulated;
  std::optional<rig::StartedRig> on_devices;
  rig::StartedRig* started = nullptr;
  if (a.virtual_rig) {
    twin::EmulatedRigOptions o;
    o.bus_baud = a.virtual_baud;
    o.timing.usb_latency_ms = a.usb_latency_ms;
    o.timing.imu_latency_ms = a.imu_latency_ms;
    o.reply_timeout_ms = a.reply_timeout_ms;
    o.imu_reply_timeout_ms = a.imu_timeout_ms;
    if (a.sched_fifo_priority) o.sched_fifo_priority = *a.sched_fifo_priority;
    o.imu_threads = a.imu_threads;
    if (a.rate > 0.0) o.rate_hz = a.rate;
    o.faults = *faults;
    auto e = twin::startEmulatedRig(model, model, *params, *reference, o, clock, &failure);
    if (!e) return startFailed(e.error().message);
    emulated = std::move(*e);
    started = &emulated->started;
    const auto p = emulated->devices->paths();
    std::printf("softshape run: emulated rig: bus %s, IMUs", p.bus.c_str());
    for (const auto& s : p.imus) std::printf(" %s", s.c_str());
    std::printf("\n");
    for (const auto& n : emulated->notes) std::printf("  note: %s\n", n.c_str());
  } else {
    auto c = rig::loadRigFile(a.devices, model);
    if (!c) return failRun(c.error().message);
    rig::RigConfig config = *c;
    if (a.rate > 0.0) config.rate_hz = a.rate;
    if (a.reply_timeout_ms) config.reply_timeout_ms = *a.reply_timeout_ms;
    if (a.imu_timeout_ms) config.imu_reply_timeout_ms = *a.imu_timeout_ms;
    if (a.sched_fifo_priority) config.sched_fifo_priority = *a.sched_fifo_priority;
    if (a.imu_threads) config.imu_threads = true;
    auto s = rig::startRig(model, *params, *reference, config, clock, &failure);
    if (!s) return startFailed(s.error().message);
    on_devices = std::move(*s);
    started = &*on_devices;
  }
  for (const auto& w : started->warnings) std::printf("  warning: %s\n", w.c_str());
  rig::RigRunner& runner = *started->runner;
  const rig::RigConfig& config = runner.config();
  std::printf("softshape run: robot %s, controller %s (%s), %.3g s at %.4g Hz, log %s\n",
              model.name.c_str(),
              a.controller.c_str(),
              a.gains.c_str(),
              a.duration,
              config.rate_hz,
              a.out.c_str());
  std::fflush(stdout);
  rig::RunOptions ro;
  ro.duration_s = a.duration;
  ro.log_path = a.out;
  // Faults are timed from here: the loop's first tick follows within one period.
  if (emulated) emulated->release();
  const rig::RunReport report = runner.run(ro);
  std::printf("%s", rig::formatReport(model, report).c_str());
  if (emulated)
    for (const auto& e : emulated->devices->firedFaults())
      std::printf("  injected: %s at %.3f s\n", twin::describe(e).c_str(), e.at_s);
  return runExitStatus(report);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

void addRunCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand(
      "run", "Closed loop on the rig (--devices rig.yaml) or the emulated rig (--virtual)");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv1_rig, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option(
         "--controller", args->controller, "pd, pid, pdplus, pidplus, psatid-tanh, psatid-poly")
      ->capture_default_str();
  cmd->add_option("--gains",
                  args->gains,
                  "kp=..,kd=..,ki=..[,p=2]; default: the thesis's hardware gains for sv1/sv2 "
                  "(Tables VI/VII)");
  cmd->add_option("--target", args->target, "actuated target q̄_a (rad, rad, m), comma separated");
  cmd->add_option("--passive-target", args->passive_target, "passive target q̄_u (rad)");
  cmd->add_option("--duration", args->duration, "run time [s], > 0")
      ->capture_default_str()
      ->check(numberIn(0.0, experiment::kMaxDuration, "s", true));
  cmd->add_option("--devices", args->devices, "rig.yaml (ports, IDs, IMU mounts, limits)");
  cmd->add_flag("--virtual", args->virtual_rig, "start the emulated rig in-process");
  cmd->add_option("--rate", args->rate, "control rate [Hz] (overrides rig.yaml; 1..1000)")
      ->check(numberIn(1.0, 1000.0, "Hz"));
  cmd->add_option("--virtual-baud", args->virtual_baud, "bus line rate of the emulated rig [bit/s]")
      ->capture_default_str()
      ->check(integerIn(9600, 4'500'000, "bit/s"));
  cmd->add_option("--faults",
                  args->faults,
                  std::string("--virtual: faults of the emulated devices, ") +
                      twin::kDeviceFaultsSyntax +
                      "; T counts from the loop's start (docs/rig.md \"Faults\")");
  cmd->add_option("--usb-latency-ms",
                  args->usb_latency_ms,
                  "--virtual: extra delay per bus reply (USB latency) [ms], 0..1000")
      ->check(numberIn(0.0, 1000.0, "ms"));
  cmd->add_option("--imu-latency-ms",
                  args->imu_latency_ms,
                  "--virtual: extra delay per BNO055 reply (USB latency) [ms], 0..1000")
      ->check(numberIn(0.0, 1000.0, "ms"));
  cmd->add_option("--reply-timeout-ms",
                  args->reply_timeout_ms,
                  "bus reply allowance beyond the wire time [ms], 0..1000 (default: rig.yaml's "
                  "bus.reply_timeout; --virtual: derived from the emulators)")
      ->check(numberIn(0.0, 1000.0, "ms"));
  cmd->add_option("--imu-timeout-ms",
                  args->imu_timeout_ms,
                  "whole BNO055 reply timeout [ms], 1..1000 (default: rig.yaml's "
                  "imu_reply_timeout; --virtual: derived from the emulators)")
      ->check(numberIn(1.0, 1000.0, "ms"));
  cmd->add_option("--sched-fifo-priority",
                  args->sched_fifo_priority,
                  "SCHED_FIFO priority of the loop (and the emulators), 0 = normal scheduler, "
                  "0..99 (default: rig.yaml's loop.sched_fifo_priority; --virtual: 40)")
      ->check(integerIn(0, 99, ""));
  cmd->add_flag("--imu-threads",
                args->imu_threads,
                "read each BNO055 on its own thread (rig.yaml's loop.imu_threads; needed above "
                "about 300 Hz with two IMUs)");
  cmd->add_flag("--force", args->force, "replace an existing --out log");
  cmd->add_option("--out", args->out, "CSV log, one record per tick (and its <out>.json)")
      ->capture_default_str();
  cmd->footer(kExitStatusHelp);
  cmd->callback([args, &exit_code]() { exit_code = runRun(*args); });
}

const SubcommandRegistrar kRegistrar{60, addRunCommand};
}  // namespace
}  // namespace softshape::cli
