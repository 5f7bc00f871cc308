// End-to-end rig tests: the real drivers (DynamixelBus, Bno055) and the RigRunner over real
// pseudo-terminals against the emulators, driven by the simulated robot in lockstep with a
// FakeClock (deterministic plant time; no timing assertions).
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "softshape/control/control_stack.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/hw/dynamixel/xh430.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"
#include "softshape/ident/identification.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/rig/rig_config.hpp"
#include "softshape/rig/rig_runner.hpp"
#include "softshape/rig/rig_start.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/twin/digital_twin_devices.hpp"

#include "softshape_testing.hpp"

namespace softshape::rig {
namespace {

constexpr double kDt = 0.01;
const char* kController = "pdplus";
const char* kGains = "kp=15,kd=0.5";

const Model& sv2() {
  static const Model model = buildModel(loadRobot("sv2").value()).value();
  return model;
}

VectorX target() {
  return (VectorX(3) << 0.25, -0.1, -0.002).finished();
}

control::ControlStack makeStack(const Model& model) {
  auto params = control::makeController(model, kController, kGains).value();
  std::vector<control::Setpoint> sp(1);
  sp[0].target = target();
  sp[0].hold_time = 100.0;
  auto ref = control::SetpointReference::create(model, sp).value();
  control::ControlStackOptions o;
  o.period = kDt;
  return control::ControlStack::create(model, params, ref, o).value();
}

/// Waits (bounded, real time) until the bus emulator has handled every packet the driver sent, so
/// the goal currents of the previous tick are in force before the robot steps.
void waitForBus(twin::DigitalTwinDevices& d, std::uint64_t packets) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (d.bus().stats().requests < packets && std::chrono::steady_clock::now() < give_up)
    std::this_thread::yield();
}

struct CsvLog {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  [[nodiscard]] int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

CsvLog readCsv(const std::string& path) {
  CsvLog log;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) log.header.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> row;
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    log.rows.push_back(row);
  }
  return log;
}

std::string logPath() {
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& ch : name)
    if (ch == '/') ch = '_';
  return ::testing::TempDir() + "rig_test_log_" + std::to_string(getpid()) + "_" + name + ".csv";
}

/// One emulated rig plus a runner on it.
class Rig {
 public:
  /// The emulators' robot simulates `plant` (by default the controller's own model); the runner
  /// and its ControlStack (`stack`, by default makeStack) use the nominal sv2().
  explicit Rig(twin::DigitalTwinOptions options = {},
               const Model* plant = nullptr,
               std::optional<control::ControlStack> stack = std::nullopt) {
    const Model& model = sv2();
    options.robot.lockstep = true;
    options.robot.motor_zero_angle = 0.7;  // the encoders' arbitrary zero
    options.bus.wire_baud = 1'000'000;
    options.imu.model_wire_time = false;
    devices_ = std::move(
        twin::DigitalTwinDevices::create(plant != nullptr ? *plant : model, clock_, options)
            .value());
    const auto paths = devices_->paths();
    bus_port_ = std::move(hw::PosixSerialPort::open(paths.bus, 1'000'000).value());
    std::vector<hw::SerialPort*> imus;
    for (const auto& p : paths.imus) {
      imu_ports_.push_back(std::move(hw::PosixSerialPort::open(p, 115200).value()));
      imus.push_back(imu_ports_.back().get());
    }
    config_ = defaultRigConfig(model, paths.bus, 1'000'000, paths.imus);
    config_.safety.ramp_down_ticks = 5;
    // Generous real-time reply allowances: the test machine is shared and loaded, and the plant
    // runs on the FakeClock, so a long allowance costs only test time, never plant time.
    config_.reply_timeout_ms = 100.0;
    config_.imu_reply_timeout_ms = 100.0;
    if (!stack) stack.emplace(makeStack(model));
    runner_ = std::move(
        RigRunner::create(model, std::move(*stack), config_, *bus_port_, imus, clock_).value());
  }

  /// Runs `duration` seconds; `inject(tick)` runs before each tick's I/O; the robot's true q at
  /// t = snapshot_t is kept.
  RunReport run(double duration,
                const std::function<void(std::uint64_t)>& inject = {},
                double snapshot_t = -1.0) {
    RunOptions o;
    o.duration_s = duration;
    o.log_path = log_path_;
    o.handle_signals = false;
    o.pre_tick = [&](std::uint64_t tick, double t, std::uint64_t packets) {
      waitForBus(*devices_, packets);
      devices_->robot().stepTo(t);
      if (std::abs(t - snapshot_t) < kDt / 2) snapshot_ = devices_->robot().configuration();
      if (inject) inject(tick);
    };
    return runner_->run(o);
  }

  void expectTorqueOffOnEveryMotor() {
    for (std::uint8_t id : devices_->motorIds())
      EXPECT_EQ(devices_->bus().readItem(id, hw::xh430::kAddrTorqueEnable, 1), 0)
          << "ID " << int(id);
  }

  /// One record per tick, tick indices 0, 1, 2, ... without gaps, the last one the final tick.
  CsvLog expectCompleteLog(const RunReport& r) {
    CsvLog log = readCsv(log_path_);
    EXPECT_EQ(r.log_dropped, 0u);
    EXPECT_EQ(r.log_written, r.ticks);
    EXPECT_EQ(log.rows.size(), r.ticks);
    const int tick = log.column("tick");
    EXPECT_GE(tick, 0);
    for (std::size_t i = 0; i < log.rows.size() && tick >= 0; ++i) {
      const double index = log.rows[i][static_cast<std::size_t>(tick)];
      EXPECT_EQ(index, static_cast<double>(i)) << "gap at row " << i;
      if (index != static_cast<double>(i)) break;
    }
    return log;
  }

  FakeClock clock_;
  std::unique_ptr<twin::DigitalTwinDevices> devices_;
  std::unique_ptr<hw::PosixSerialPort> bus_port_;
  std::vector<std::unique_ptr<hw::PosixSerialPort>> imu_ports_;
  RigConfig config_;
  std::unique_ptr<RigRunner> runner_;
  std::string log_path_{logPath()};
  VectorX snapshot_;
};

/// The same controller on the same simulated robot in process, through the one closed loop
/// (loop::ClosedLoop on loop::SimBackend, stack path, noise-free IMU model, 4096-count encoders):
/// the true configuration at t = duration − one period (the loop's tick times start at 0, the
/// rig's at one period).
VectorX inProcessRun(double duration) {
  const Model& model = sv2();
  const auto params = control::makeController(model, kController, kGains).value();
  const auto reference =
      control::SetpointReference::create(model, {control::Setpoint{target(), 100.0}}).value();
  loop::LoopOptions o;
  o.path = loop::ControlPath::kStack;
  o.period = kDt;
  o.duration = duration - kDt;
  auto closed_loop = loop::ClosedLoop::create(model, params, reference, o).value();
  auto backend = loop::SimBackend::create(model, {}).value();
  const loop::LoopResult r = closed_loop.run(*backend);
  EXPECT_EQ(r.status, loop::LoopStatus::kCompleted) << r.message;
  return backend->state().head(model.nq);
}

TEST(RigLoop, ClosedLoopThroughEmulatorsMatchesInProcessSimulation) {
  constexpr double kDuration = 2.0;
  Rig rig;
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  const RunReport r = rig.run(kDuration, {}, kDuration);
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  EXPECT_TRUE(r.torque_off_confirmed);
  rig.expectTorqueOffOnEveryMotor();
  rig.expectCompleteLog(r);
  ASSERT_EQ(rig.snapshot_.size(), 5);

  const VectorX reference = inProcessRun(kDuration);
  ASSERT_EQ(reference.size(), 5);
  const VectorX q_bar = target();
  // Both runs reached the target (within 5 %) ...
  EXPECT_LT((reference.head(3) - q_bar).norm(), 0.05 * q_bar.norm());
  EXPECT_LT((rig.snapshot_.head(3) - q_bar).norm(), 0.05 * q_bar.norm());
  // ... and agree within the effect of the sensor quantisation (IMU 2^-14, encoder 4096/rev;
  // observed: ~2e-4 rad, ~2e-6 m).
  for (Index k = 0; k < 5; ++k)
    EXPECT_NEAR(rig.snapshot_[k], reference[k], !sv2().isAngle(static_cast<int>(k)) ? 1e-4 : 3e-3)
        << sv2().coordinateName(static_cast<int>(k));
  // The estimate the rig ended with is close to the robot's true configuration.
  EXPECT_NEAR(r.final_q[0], rig.devices_->robot().configuration()[0], 0.02);
}

/// SV2 with S1 20 % stiffer and 20 % less damped than the nominal sv2(): the emulated plant of
/// the identification test.
const Model& sv2Mismatched() {
  static const Model model = [] {
    RobotDescription d = loadRobot("sv2").value();
    d.segments[0].youngs_modulus *= 1.2;
    d.segments[0].damping_eta = *d.segments[0].damping_eta * 0.8;
    return buildModel(d).value();
  }();
  return model;
}

TEST(RigLoop, IdentifyRecoversStiffnessAndDampingFromAVirtualRigLog) {
  const Model& nominal = sv2();
  const Model& truth = sv2Mismatched();
  // Set-points on the actuated S1 (Δx, Δy, δL ≤ 0: tendons only pull), 2.5 s each.
  const std::vector<control::Setpoint> sequence{
      {(VectorX(3) << 0.25, 0.0, -0.002).finished(), 2.5},
      {(VectorX(3) << 0.0, 0.2, -0.003).finished(), 2.5},
      {(VectorX(3) << -0.2, -0.1, -0.002).finished(), 2.5},
      {(VectorX(3) << 0.1, -0.2, -0.004).finished(), 2.5}};
  double duration = 0.0;
  for (const auto& sp : sequence) duration += sp.hold_time;
  auto params = control::makeController(nominal, kController, kGains).value();
  auto ref = control::SetpointReference::create(nominal, sequence).value();
  control::ControlStackOptions so;
  so.period = kDt;
  auto stack = control::ControlStack::create(nominal, params, ref, so).value();
  // The emulated XH430s are ideal actuators here (no stall cap, no torque–speed line). Why: a rig
  // log's F_ is the tension of the goal currents written at the tick (rig_runner), the demand, not
  // the tension applied: the rig has no tension sensor, and the only current it reads, Present
  // Current, is sampled at the start of the tick, i.e. of the previous hold (see below), so no
  // column of a rig log carries the tension applied over the hold whose dynamics identify fits.
  // With the real motor the torque–speed line lowers the applied tension while the tendon retracts
  // and the missing force reads as damping (S1's η came out 54 % high). In simulation the log's F_
  // is the hold's applied tension (docs/log-format.md); on a rig, identify from holds where the
  // line does not bind (docs/actuators.md). This test checks the rig's log pipeline, not the motor.
  twin::DigitalTwinOptions twin_options;
  twin_options.robot.plant.torque_limit = false;
  twin_options.robot.plant.speed_limit = false;
  Rig rig(twin_options, &truth, std::move(stack));
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  const RunReport r = rig.run(duration);
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  rig.expectCompleteLog(r);

  auto data = ident::readLogCsv(nominal, rig.log_path_);
  ASSERT_TRUE(data) << data.error().message;
  // Identification takes τ row i as the force held over [t_i, t_{i+1}]: the rig log's F_ at tick
  // i is the tension of the goal currents written at tick i (with the present current read at
  // tick i instead, i.e. the previous goal, S1's η came out 4.7 % low, 9 standard errors).
  // The rig's q_ is the estimate (IMU quantised to 2^-14 rad, 4096-count encoders) and τ = J_T F_
  // the quantised, dithering tension, so the robot is never at rest: the quasi-static thresholds of
  // the stack-path identification test (tests/ident/identification_test.cpp, which explains them).
  ident::IdentificationOptions o;
  o.steady_velocity_tolerance = 0.1;
  o.steady_acceleration_tolerance = 10.0;
  o.steady_elongation_velocity_tolerance = 0.01;
  o.steady_elongation_acceleration_tolerance = 1.0;
  auto id = ident::identifyParameters(nominal, *data, o);
  ASSERT_TRUE(id) << id.error().message;
  std::printf("rig: %d steady, %d dynamic samples, ranks %d/%d, rms %.3e/%.3e\n",
              id->steady_samples,
              id->dynamic_samples,
              id->stiffness_rank,
              id->damping_rank,
              id->stiffness_rms,
              id->damping_rms);
  for (std::size_t i = 0; i < id->stiffness.size(); ++i) {
    const auto& seg = truth.description.segments[i];
    std::printf("%s rel. error %.2e (se %.2e), %s rel. error %.2e (se %.2e)\n",
                id->stiffness[i].name.c_str(),
                id->stiffness[i].value / seg.youngs_modulus - 1.0,
                id->stiffness[i].standard_error / seg.youngs_modulus,
                id->damping[i].name.c_str(),
                id->damping[i].value / *seg.damping_eta - 1.0,
                id->damping[i].standard_error / *seg.damping_eta);
  }
  ASSERT_EQ(id->stiffness.size(), 2u);
  EXPECT_EQ(id->stiffness_rank, 2);
  EXPECT_GT(id->steady_samples, 200);
  const auto& s1 = truth.description.segments[0];
  // Tolerances (lockstep on a FakeClock, no noise source: the run is deterministic). Measured:
  // E error −2.0e-3 with a reported standard error of 2.5e-4 (8 standard errors): the residuals are
  // correlated (the current dither and the estimate's quantisation are not white), so the standard
  // error understates the scatter and E's tolerance rests on the measured error: 1e-2 is 5× it and
  // 20× tighter than the 20 % mismatch. η: error 8e-4, standard error 2.3e-3; 1e-2 is 4.3 standard
  // errors and 20× tighter than the mismatch.
  EXPECT_NEAR(id->stiffness[0].value / s1.youngs_modulus, 1.0, 1e-2);
  EXPECT_NEAR(id->damping[0].value / *s1.damping_eta, 1.0, 1e-2);
  // The passive S2 (its plant values are the nominal ones): its modulus is well identified through
  // gravity (error 6e-4, standard error 8e-4), asserted as S1's; its damping, seen only through the
  // motion the coupling induces in the quantised estimate, comes out ~23 % low (34 standard
  // errors: a bias, not scatter) and is not asserted.
  const auto& s2 = truth.description.segments[1];
  EXPECT_NEAR(id->stiffness[1].value / s2.youngs_modulus, 1.0, 1e-2);
  std::filesystem::remove(rig.log_path_);
  std::filesystem::remove(runlog::sidecarPath(rig.log_path_));
}

struct FaultCase {
  const char* name;
  std::function<void(twin::DigitalTwinDevices&)> inject;
  RigFault fault;
  rt::SafetyReason reason;  ///< checked when fault == kSafety
};

class RigFaults : public ::testing::TestWithParam<int> {};

std::vector<FaultCase> faultCases() {
  return {
      {"motor_stops_answering",
       [](twin::DigitalTwinDevices& d) { d.bus().setSilent(2, true); },
       RigFault::kSafety,
       rt::SafetyReason::kBusErrors},
      {"crc_burst",
       [](twin::DigitalTwinDevices& d) { d.bus().corruptNextReplies(3, 10); },
       RigFault::kSafety,
       rt::SafetyReason::kBusErrors},
      {"overload",
       [](twin::DigitalTwinDevices& d) {
         d.bus().injectHardwareError(1, hw::xh430::HardwareErrorBit::kOverload);
       },
       RigFault::kMotorHardwareError,
       rt::SafetyReason::kNone},
      {"imu_reset",
       [](twin::DigitalTwinDevices& d) { d.imu(1).reset(); },
       RigFault::kImuReset,
       rt::SafetyReason::kNone},
      {"imu_ee_replies",
       [](twin::DigitalTwinDevices& d) {
         hw::VirtualBno055Faults f;
         f.over_run_probability = 1.0;
         d.imu(0).setFaults(f);
       },
       RigFault::kSafety,
       rt::SafetyReason::kSensorStale},
      {"imu_stale",
       [](twin::DigitalTwinDevices& d) { d.imu(0).setResponding(false); },
       RigFault::kSafety,
       rt::SafetyReason::kSensorStale},
  };
}

TEST_P(RigFaults, LeadToTheDocumentedSafeReactionWithTorqueOffAndACompleteLog) {
  const FaultCase c = faultCases()[static_cast<std::size_t>(GetParam())];
  SCOPED_TRACE(c.name);
  twin::DigitalTwinOptions o;
  o.imu.boot_time = std::chrono::nanoseconds(0);  // a reset chip answers at once, in CONFIGMODE
  Rig rig(o);
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  constexpr std::uint64_t kFaultTick = 40;
  const RunReport r = rig.run(2.0, [&](std::uint64_t tick) {
    if (tick == kFaultTick) c.inject(*rig.devices_);
  });
  EXPECT_EQ(r.fault, c.fault) << toString(r.fault) << ": " << r.fault_message;
  if (c.fault == RigFault::kSafety) {
    EXPECT_EQ(r.verdict.reason, c.reason) << r.fault_message;
    EXPECT_GE(r.verdict.action, rt::SafetyAction::kRampDown) << r.fault_message;
  }
  EXPECT_GE(r.fault_tick, kFaultTick);
  EXPECT_LT(r.fault_tick, kFaultTick + 10);
  rig.expectTorqueOffOnEveryMotor();
  const CsvLog log = rig.expectCompleteLog(r);
  ASSERT_FALSE(log.rows.empty());
  // The log runs up to the fault: the run ended within the ramp of the fault, the last record is
  // the torque-off tick with zero goal currents.
  EXPECT_LE(r.ticks, r.fault_tick + 1 + rig.config_.safety.ramp_down_ticks + 1);
  const auto& last = log.rows.back();
  EXPECT_EQ(last[static_cast<std::size_t>(log.column("safety_action"))],
            static_cast<double>(rt::SafetyAction::kTorqueOff));
  EXPECT_EQ(last[static_cast<std::size_t>(log.column("fault"))], static_cast<double>(c.fault));
  for (const char* m : {"M1", "M2", "M3", "M4"})
    EXPECT_EQ(last[static_cast<std::size_t>(log.column(std::string("goal_lsb_") + m))], 0.0) << m;
  // Before the fault the loop was healthy.
  EXPECT_EQ(log.rows[kFaultTick - 1][static_cast<std::size_t>(log.column("fault"))], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Injected,
                         RigFaults,
                         ::testing::Range(0, 6),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return std::string(
                               faultCases()[static_cast<std::size_t>(param_info.param)].name);
                         });

TEST(RigLoop, ShortCrcBurstWithinTheToleranceIsRiddenThrough) {
  Rig rig;
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  const RunReport r = rig.run(1.0, [&](std::uint64_t tick) {
    if (tick == 30) rig.devices_->bus().corruptNextReplies(3, 2);  // 2 bad ticks, 2 tolerated
  });
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  EXPECT_GE(r.bus_counters.crc_errors, 2u);
  EXPECT_TRUE(r.torque_off_confirmed);
  rig.expectTorqueOffOnEveryMotor();
  rig.expectCompleteLog(r);
}

TEST(RigLoop, StopRequestRampsDownAndLeavesTorqueOff) {
  Rig rig;
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  constexpr std::uint64_t kStopTick = 50;
  const RunReport r = rig.run(10.0, [&](std::uint64_t tick) {
    if (tick == kStopTick) rig.runner_->requestStop();
  });
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  EXPECT_TRUE(r.stopped_by_request);
  EXPECT_TRUE(r.torque_off_confirmed);
  const std::uint32_t n = rig.config_.safety.ramp_down_ticks;
  EXPECT_EQ(r.ticks, kStopTick + n);
  rig.expectTorqueOffOnEveryMotor();
  const CsvLog log = rig.expectCompleteLog(r);
  // The goal current of a pulling motor falls linearly to zero over the ramp.
  int col = -1;
  double start = 0.0;
  for (const char* m : {"M1", "M2", "M3", "M4"}) {
    const int c = log.column(std::string("goal_lsb_") + m);
    if (std::abs(log.rows[kStopTick - 1][static_cast<std::size_t>(c)]) > std::abs(start)) {
      col = c;
      start = log.rows[kStopTick - 1][static_cast<std::size_t>(c)];
    }
  }
  ASSERT_GE(col, 0);
  ASSERT_GT(std::abs(start), 10.0);
  double previous = std::abs(start) + 1.0;
  for (std::uint64_t i = kStopTick; i < r.ticks; ++i) {
    const double v = std::abs(log.rows[i][static_cast<std::size_t>(col)]);
    EXPECT_LT(v, previous) << "tick " << i;
    previous = v;
    EXPECT_EQ(log.rows[i][static_cast<std::size_t>(log.column("stopping"))], 1.0);
  }
  EXPECT_EQ(previous, 0.0);
}

TEST(RigLoop, SigintRampsDownAndLeavesTorqueOff) {
  Rig rig;
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  RunOptions o;
  o.duration_s = 10.0;
  o.log_path = rig.log_path_;
  o.handle_signals = true;
  o.pre_tick = [&](std::uint64_t tick, double t, std::uint64_t packets) {
    waitForBus(*rig.devices_, packets);
    rig.devices_->robot().stepTo(t);
    if (tick == 30) std::raise(SIGINT);
  };
  const RunReport r = rig.runner_->run(o);
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  EXPECT_TRUE(r.stopped_by_request);
  EXPECT_EQ(r.signal, SIGINT);
  EXPECT_EQ(r.ticks, 30u + rig.config_.safety.ramp_down_ticks);
  EXPECT_TRUE(r.torque_off_confirmed);
  rig.expectTorqueOffOnEveryMotor();
  rig.expectCompleteLog(r);
}

TEST(RigLoop, RealTimeVirtualRigOnTheSteadyClock) {
  // The `softshape run --virtual` configuration: emulators and robot in real time, the robot
  // frozen (straight) until the loop starts.
  const Model& model = sv2();
  SteadyClock clock;
  twin::DigitalTwinOptions o;
  o.start_frozen = true;
  o.bus.wire_baud = 4'000'000;
  auto devices = std::move(twin::DigitalTwinDevices::create(model, clock, o).value());
  const auto paths = devices->paths();
  auto bus_port = std::move(hw::PosixSerialPort::open(paths.bus, 4'000'000).value());
  std::vector<std::unique_ptr<hw::PosixSerialPort>> imu_ports;
  std::vector<hw::SerialPort*> imus;
  for (const auto& p : paths.imus) {
    imu_ports.push_back(std::move(hw::PosixSerialPort::open(p, 115200).value()));
    imus.push_back(imu_ports.back().get());
  }
  RigConfig config = defaultRigConfig(model, paths.bus, 4'000'000, paths.imus);
  config.reply_timeout_ms = 100.0;  // a loaded test machine must not turn into bus faults
  config.imu_reply_timeout_ms = 100.0;
  config.safety.max_sensor_age_s = 1.0;
  config.safety.max_consecutive_bus_errors = 50;  // this test is about the real-time path
  auto runner =
      std::move(RigRunner::create(model, makeStack(model), config, *bus_port, imus, clock).value());
  {
    const Status setup = runner->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  EXPECT_EQ(devices->robot().configuration().norm(), 0.0);  // frozen through the setup
  devices->robot().setFrozen(false);
  RunOptions ro;
  ro.duration_s = 1.0;
  ro.log_path = logPath();
  ro.handle_signals = false;
  const RunReport r = runner->run(ro);
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message << "\n" << formatReport(model, r);
  EXPECT_TRUE(r.torque_off_confirmed);
  for (std::uint8_t id : devices->motorIds())
    EXPECT_EQ(devices->bus().readItem(id, hw::xh430::kAddrTorqueEnable, 1), 0);
  EXPECT_EQ(r.log_written, r.ticks);
  EXPECT_EQ(readCsv(ro.log_path).rows.size(), r.ticks);
  // The robot moved toward the target (bending toward +Δx).
  EXPECT_GT(devices->robot().configuration()[0], 0.01);
}

TEST(RigLoop, SteadyStateTicksDoNotAllocateOnTheLoopThread) {
  // The counter counts this thread's operator new, not the emulators' or the log writer's.
  {
    const std::uint64_t before = testing::threadAllocationCount();
    std::thread([] { delete new int(1); }).join();  // another thread: not counted
    int* volatile p = new int(2);
    delete p;
    ASSERT_EQ(testing::threadAllocationCount() - before, 2u);  // this one and std::thread's state
  }
  Rig rig;
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  // Ticks kWarmUp .. kWarmUp + kMeasured - 1, after set-up, log start and a few warm-up ticks; the
  // test's own lockstep work at the start of each tick (waiting for the bus, stepping the robot)
  // is measured and left out.
  constexpr std::uint64_t kWarmUp = 20;
  constexpr std::uint64_t kMeasured = 150;
  std::uint64_t start = 0;
  std::uint64_t end = 0;
  std::uint64_t in_hook = 0;
  RunOptions o;
  o.duration_s = 2.0;
  o.log_path = rig.log_path_;
  o.handle_signals = false;
  o.pre_tick = [&](std::uint64_t tick, double t, std::uint64_t packets) {
    const std::uint64_t enter = testing::threadAllocationCount();
    if (tick == kWarmUp) start = enter;
    if (tick == kWarmUp + kMeasured) end = enter;
    waitForBus(*rig.devices_, packets);
    rig.devices_->robot().stepTo(t);
    if (tick >= kWarmUp && tick < kWarmUp + kMeasured)
      in_hook += testing::threadAllocationCount() - enter;
  };
  const RunReport r = rig.runner_->run(o);
  EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
  ASSERT_GT(r.ticks, kWarmUp + kMeasured);
  ASSERT_GE(end, start + in_hook);
  EXPECT_EQ(end - start - in_hook, 0u) << "heap allocations in " << kMeasured << " rig ticks";
  rig.expectCompleteLog(r);
}

TEST(RigLoop, ALogWriteFailureRampsDownStopsTheRunAndReportsTheRecordIncomplete) {
  // The log is a link to /dev/full: it opens, and its rows fail once the stream buffer is flushed.
  const std::filesystem::path dir =
      ::testing::TempDir() + "rig_full_log_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::filesystem::path link = dir / "full.csv";
  std::filesystem::remove(link);
  std::filesystem::create_symlink("/dev/full", link);
  Rig rig;
  rig.log_path_ = link.string();
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  const RunReport r = rig.run(10.0);
  EXPECT_EQ(r.fault, RigFault::kLogWrite) << r.fault_message;
  EXPECT_FALSE(r.log_complete);
  EXPECT_NE(r.log_error.find("No space left on device"), std::string::npos) << r.log_error;
  EXPECT_NE(r.fault_message.find("the record is incomplete"), std::string::npos) << r.fault_message;
  // Found within a few ticks, then the ramp-down of a stop (its first step at the fault tick):
  // torque off at the last step, and the run ends there.
  EXPECT_LT(r.fault_tick, 50u);
  EXPECT_EQ(r.ticks, r.fault_tick + rig.config_.safety.ramp_down_ticks);
  EXPECT_TRUE(r.torque_off_confirmed);
  rig.expectTorqueOffOnEveryMotor();
  EXPECT_NE(formatReport(sv2(), r).find("FAULT at tick"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(RigLoop, ALogThatCannotBeCreatedRefusesTheRunBeforeTheFirstTick) {
  Rig rig;
  rig.log_path_ = ::testing::TempDir() + "no_such_folder_" + std::to_string(getpid()) + "/log.csv";
  {
    const Status setup = rig.runner_->setup();
    ASSERT_TRUE(setup.isOk()) << setup.message();
  }
  const RunReport r = rig.run(1.0);
  EXPECT_EQ(r.ticks, 0u);
  EXPECT_FALSE(r.log_complete);
  EXPECT_NE(r.log_error.find("cannot write the log"), std::string::npos) << r.log_error;
  EXPECT_TRUE(r.torque_off_confirmed);
  rig.expectTorqueOffOnEveryMotor();
}

TEST(RigStart, StartsTheEmulatedRigAndSaysWhereAStartFails) {
  const Model& model = sv2();
  const auto params = control::makeController(model, kController, kGains).value();
  std::vector<control::Setpoint> sp(1);
  sp[0].target = target();
  sp[0].hold_time = 100.0;
  const auto reference = control::SetpointReference::create(model, sp).value();
  SteadyClock clock;
  twin::DigitalTwinOptions o;
  o.start_frozen = true;
  auto devices = std::move(twin::DigitalTwinDevices::create(model, clock, o).value());
  const auto paths = devices->paths();
  const RigConfig config = emulatedRigConfig(model, paths.bus, devices->busBaud(), paths.imus);
  {
    RigStartFailure failure = RigStartFailure::kInput;
    auto started = startRig(model, params, reference, config, clock, &failure);
    ASSERT_TRUE(started) << started.error().message;
    EXPECT_EQ(failure, RigStartFailure::kNone);
    ASSERT_NE(started->runner, nullptr);
    EXPECT_EQ(started->imu_ports.size(), 2u);
    // Set up: every motor holds torque (zero goal current) until the run.
    for (std::uint8_t id : devices->motorIds())
      EXPECT_EQ(devices->bus().readItem(id, hw::xh430::kAddrTorqueEnable, 1), 1);
    devices->robot().setFrozen(false);
    RunOptions ro;
    ro.duration_s = 0.2;
    ro.handle_signals = false;
    const RunReport r = started->runner->run(ro);
    EXPECT_EQ(r.fault, RigFault::kNone) << r.fault_message;
    EXPECT_TRUE(r.torque_off_confirmed);
  }
  // The input, before any device: a rate out of range.
  RigConfig bad_rate = config;
  bad_rate.rate_hz = 0.0;
  RigStartFailure failure = RigStartFailure::kNone;
  auto refused = startRig(model, params, reference, bad_rate, clock, &failure);
  ASSERT_FALSE(refused);
  EXPECT_EQ(failure, RigStartFailure::kInput);
  EXPECT_NE(refused.error().message.find("loop.rate"), std::string::npos)
      << refused.error().message;
  // The devices: a bus port that does not exist.
  RigConfig no_port = config;
  no_port.bus_port = "/dev/no_such_softshape_port";
  refused = startRig(model, params, reference, no_port, clock, &failure);
  ASSERT_FALSE(refused);
  EXPECT_EQ(failure, RigStartFailure::kDevices);
  EXPECT_NE(refused.error().message.find("/dev/no_such_softshape_port"), std::string::npos)
      << refused.error().message;
}

TEST(RigLoop, SetupRefusesAMotorWithTheWrongModel) {
  twin::DigitalTwinOptions o;
  const auto& motors = sv2().motors;
  for (std::size_t k = 0; k < motors.size(); ++k) {
    hw::VirtualMotorSpec s;
    s.id = static_cast<std::uint8_t>(motors[k].id);
    s.plant_motor = k;
    if (k == 2) s.model_number = 1020;
    o.bus.motors.push_back(s);
  }
  Rig rig(o);
  const Status s = rig.runner_->setup();
  ASSERT_FALSE(s.isOk());
  EXPECT_NE(s.message().find("3"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace softshape::rig
