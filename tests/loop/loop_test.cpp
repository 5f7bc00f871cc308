// The one closed loop: its stages one by one, what every log column holds on both paths, the
// divergence and workspace watches, a scripted backend (the order of the calls, failures), and no
// allocation per tick.
#include <cmath>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <limits>
#include <memory>
#include <vector>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"

#include "softshape_testing.hpp"

namespace softshape::loop {
namespace {

Model builtin(const char* name) {
  return buildModel(loadRobot(name).value()).value();
}

struct Fixture {
  explicit Fixture(const char* robot,
                   ControlPath path,
                   std::vector<double> target,
                   const char* law = "pidplus",
                   const char* gains = "kp=10,kd=1,ki=5")
      : model(builtin(robot)) {
    params = control::makeController(model, law, gains).value();
    VectorX t = Eigen::Map<const VectorX>(target.data(), static_cast<Index>(target.size()));
    const bool passive = t.size() == model.numUnactuated() && model.numUnactuated() > 0;
    reference.emplace(control::SetpointReference::create(model,
                                                         {control::Setpoint{t, 1e9}},
                                                         passive ? control::TargetSpace::kPassive
                                                                 : control::TargetSpace::kActuated)
                          .value());
    options.path = path;
    options.duration = 1.0;
  }
  ClosedLoop makeLoop() const {
    auto l = ClosedLoop::create(model, params, *reference, options);
    EXPECT_TRUE(l) << (l ? "" : l.error().message);
    return std::move(*l);
  }
  std::unique_ptr<SimBackend> makeBackend(const SimBackendOptions& o = {}) const {
    auto b = SimBackend::create(model, o);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    return std::move(*b);
  }
  Model model;
  control::ControllerParams params;
  std::optional<control::SetpointReference> reference;
  LoopOptions options;
};

double cell(const runlog::Table& log, int row, const std::string& column) {
  const int c = log.column(column);
  EXPECT_GE(c, 0) << column;
  return c >= 0 ? log.at(row, c) : std::nan("");
}

TEST(ClosedLoop, StackPathLogColumnsHoldWhatEachStageProduced) {
  Fixture f("sv2", ControlPath::kStack, {0.3, 0.0});
  ClosedLoop loop = f.makeLoop();
  // The ideal actuator: the plant applies the held tension itself, so F_ is the motor model of
  // F_cmd (the real motor's F_ is the tension after the torque–speed line:
  // AppliedTensionLogIsTheHoldAverageBelowTheDemand).
  SimBackendOptions bo;
  bo.plant.torque_limit = false;
  bo.plant.speed_limit = false;
  auto backend = f.makeBackend(bo);
  const LoopResult r = loop.run(*backend);
  ASSERT_EQ(r.status, LoopStatus::kCompleted) << r.message;
  const runlog::Table& log = loop.log();
  ASSERT_EQ(log.rows, 101);
  EXPECT_EQ(log.columns, runlog::columnNames(f.model));
  const auto ids = runlog::coordinateIds(f.model);
  const auto tendons = runlog::tendonIds(f.model);
  const auto motors = runlog::motorIds(f.model);
  bool any_tension = false;
  for (int row = 1; row < log.rows; ++row) {
    // Commanded currents are the stack's goal currents: whole LSB, the motor model of F_cmd.
    for (int j = 0; j < f.model.numTendons(); ++j) {
      const double f_cmd = cell(log, row, "F_cmd_" + tendons[static_cast<std::size_t>(j)]);
      const int k = f.model.tendons[static_cast<std::size_t>(j)].motor;
      const MotorModel& motor = f.model.motors[static_cast<std::size_t>(k)];
      std::int32_t lsb = 0;
      (void)tensionToCurrentLsb(motor, f_cmd, lsb);
      const double i_cmd = cell(log, row, "i_cmd_" + motors[static_cast<std::size_t>(k)]);
      EXPECT_DOUBLE_EQ(i_cmd, currentLsbToDeviceCurrent(motor, lsb)) << row;
      // The plant applies the tension of that current (half an LSB from the allocation).
      const double applied = cell(log, row, "F_" + tendons[static_cast<std::size_t>(j)]);
      EXPECT_NEAR(applied, f_cmd, 0.5 * tensionPerLsb(motor) + 1e-12) << row;
      any_tension = any_tension || f_cmd > 1.0;
    }
    // The reference column is the full q̄; the estimate follows the true state.
    for (int k = 0; k < f.model.nq; ++k) {
      const auto& id = ids[static_cast<std::size_t>(k)];
      EXPECT_EQ(cell(log, row, "ref_" + id), f.reference->full(0)[k]);
      EXPECT_NEAR(cell(log, row, "q_est_" + id), cell(log, row, "q_" + id), 0.02) << id;
    }
    EXPECT_TRUE(std::isnan(cell(log, row, "tick_io_s")));  // no timing in simulation
  }
  EXPECT_TRUE(any_tension);
  // τ over the actuated coordinates is J_T F_cmd where the allocation is exact (last tick).
  const int last = log.rows - 1;
  VectorX f_cmd(f.model.numTendons());
  for (int j = 0; j < f.model.numTendons(); ++j)
    f_cmd[j] = cell(log, last, "F_cmd_" + tendons[static_cast<std::size_t>(j)]);
  const VectorX tau = f.model.tendon_jacobian * f_cmd;
  for (int a : f.model.actuated_indices) {
    if (f.model.isAngle(a)) {
      EXPECT_NEAR(cell(log, last, "tau_" + ids[static_cast<std::size_t>(a)]), tau[a], 1e-9);
    }
  }
  // The last row's command is the stack output of the last tick.
  for (int k = 0; k < f.model.numMotors(); ++k)
    EXPECT_EQ(loop.command().current_lsb[k], loop.stackOutput().current_lsb[k]);
}

// The real motor (the default plant): while a tendon retracts the torque–speed line lowers the
// tension below the held demand of the goal currents, and F_ logs what the plant applied, averaged
// over the hold (SimBackend::appliedOverHold), never more than the demand.
TEST(ClosedLoop, AppliedTensionLogIsTheHoldAverageBelowTheDemand) {
  Fixture f("sv2", ControlPath::kStack, {0.3, 0.0});
  ClosedLoop loop = f.makeLoop();
  auto backend = f.makeBackend();
  const LoopResult r = loop.run(*backend);
  ASSERT_EQ(r.status, LoopStatus::kCompleted) << r.message;
  ASSERT_GT(backend->saturation().speed, 0);
  const runlog::Table& log = loop.log();
  const auto tendons = runlog::tendonIds(f.model);
  int lowered = 0;
  for (int row = 1; row < log.rows; ++row) {
    for (int j = 0; j < f.model.numTendons(); ++j) {
      const int k = f.model.tendons[static_cast<std::size_t>(j)].motor;
      const MotorModel& motor = f.model.motors[static_cast<std::size_t>(k)];
      const double f_cmd = cell(log, row, "F_cmd_" + tendons[static_cast<std::size_t>(j)]);
      const double applied = cell(log, row, "F_" + tendons[static_cast<std::size_t>(j)]);
      EXPECT_GE(applied, 0.0) << row;
      EXPECT_LE(applied, f_cmd + 0.5 * tensionPerLsb(motor) + 1e-12) << row;
      if (applied < f_cmd - 1.0) ++lowered;
    }
  }
  EXPECT_GT(lowered, 0);
}
TEST(ClosedLoop, TorquePathAppliesTheControllerOutputAsAGeneralisedForce) {
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pdplus", "kp=5,kd=0.5");
  ClosedLoop loop = f.makeLoop();
  auto backend = f.makeBackend();
  const LoopResult r = loop.run(*backend);
  ASSERT_EQ(r.status, LoopStatus::kCompleted) << r.message;
  const runlog::Table& log = loop.log();
  const auto ids = runlog::coordinateIds(f.model);
  // Recompute the controller from the logged state: the logged τ is exactly its output.
  Data data(f.model);
  control::ControllerState state(f.model);
  VectorX tau_a(f.model.numActuated());
  VectorX q(f.model.nq), v(f.model.nq);
  for (int row = 0; row < log.rows; ++row) {
    for (int k = 0; k < f.model.nq; ++k) {
      q[k] = cell(log, row, "q_est_" + ids[static_cast<std::size_t>(k)]);
      v[k] = cell(log, row, "qd_est_" + ids[static_cast<std::size_t>(k)]);
    }
    (void)control::compute(
        f.model, data, f.params, state, q, v, f.reference->actuatedAt(0.0), 0.01, tau_a);
    for (int i = 0; i < f.model.numActuated(); ++i) {
      const int k = f.model.actuated_indices[static_cast<std::size_t>(i)];
      ASSERT_EQ(cell(log, row, "tau_" + ids[static_cast<std::size_t>(k)]), tau_a[i]) << row;
    }
    EXPECT_TRUE(std::isnan(cell(log, row, "F_cmd_T1")));
    EXPECT_EQ(cell(log, row, "F_T1"), 0.0);  // tendons slack: the force is applied directly
  }
  EXPECT_NEAR(cell(log, log.rows - 1, "q_S1_dx"), 0.2, 0.02);
}

TEST(ClosedLoop, StagesRunOneByOneWithoutAllocating) {
  for (ControlPath path : {ControlPath::kTorque, ControlPath::kStack}) {
    Fixture f("sv2", path, {0.3, 0.0});
    ClosedLoop loop = f.makeLoop();
    auto backend = f.makeBackend();
    // One whole run first (sizes the log and warms the integrator), then the stages by hand.
    (void)loop.run(*backend);
    ASSERT_TRUE(backend->start(f.model, path));
    LoopResult r;
    double t = 0.0;
    ASSERT_EQ(loop.read(*backend, t, r), StageStatus::kOk);
    loop.update(t, r);
    ASSERT_EQ(loop.write(*backend, t), StageStatus::kOk);
    ASSERT_EQ(backend->advance(t, 0.01), StageStatus::kOk);
    testing::AllocationCounter counter;
    for (int k = 1; k < 50; ++k) {
      t = 0.01 * k;
      (void)loop.read(*backend, t, r);
      loop.update(t, r);
      (void)loop.write(*backend, t);
      (void)backend->advance(t, t + 0.01);
    }
    EXPECT_EQ(counter.count(), 0u) << toString(path);
    EXPECT_GT(backend->state().head(f.model.nq).norm(), 1e-3) << toString(path);
  }
}

TEST(ClosedLoop, DivergenceStopsTheRunAndKeepsTheLog) {
  // PD with a negative damping-like effect: a huge K_P at 100 Hz on the torque path is unstable.
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=400,kd=40");
  f.options.duration = 5.0;
  ClosedLoop loop = f.makeLoop();
  auto backend = f.makeBackend();
  const LoopResult r = loop.run(*backend);
  ASSERT_NE(r.status, LoopStatus::kCompleted);
  EXPECT_LT(r.ticks, 501);
  EXPECT_EQ(loop.log().rows, r.ticks);
  EXPECT_FALSE(r.message.empty());
}

TEST(ClosedLoop, LeavingTheWorkspaceIsRecorded) {
  // Δx = 1.7 rad is beyond SV1's max_bending (1.5 rad) but well inside the divergence bound.
  Fixture f("sv1", ControlPath::kTorque, {1.7, 0.0, 0.0}, "pdplus", "kp=5,kd=0.5");
  f.options.duration = 3.0;
  ClosedLoop loop = f.makeLoop();
  auto backend = f.makeBackend();
  const LoopResult r = loop.run(*backend);
  ASSERT_EQ(r.status, LoopStatus::kCompleted) << r.message;
  ASSERT_TRUE(r.workspace_exit_time.has_value());
  EXPECT_GT(*r.workspace_exit_time, 0.0);
  EXPECT_EQ(r.workspace_exit_coordinate, f.model.segments[0].q_index[0]);
  Fixture g("sv1", ControlPath::kTorque, {0.5, 0.0, 0.0}, "pdplus", "kp=5,kd=0.5");
  ClosedLoop inside = g.makeLoop();
  auto b = g.makeBackend();
  EXPECT_FALSE(inside.run(*b).workspace_exit_time.has_value());
}

/// A backend that records the calls and fails where told.
class ScriptedBackend final : public Backend {
 public:
  explicit ScriptedBackend(const Model& model) : model_(model) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "scripted"; }
  [[nodiscard]] bool realTime() const noexcept override { return real_time; }
  [[nodiscard]] Status start(const Model& m, ControlPath /*path*/) override {
    calls.push_back("start");
    if (m.nq != model_.nq) return Error{"wrong robot"};
    return start_error.empty() ? Status::ok() : Status(Error{start_error});
  }
  StageStatus read(double t, Reading& r) noexcept override {
    calls.push_back("read");
    times.push_back(t);
    r.q.setZero();
    r.qdot.setZero();
    r.q_measured.setZero();
    r.qdot_measured.setZero();
    r.sensors.imu_quaternions.setZero();
    r.sensors.imu_quaternions.row(0).setOnes();
    r.sensors.imu_time.setConstant(t);
    r.sensors.motor_angles.setZero();
    if (state_q.size() != 0 && t >= state_from) {
      r.q = state_q;
      r.qdot = state_qdot;
    }
    return StageStatus::kOk;
  }
  StageStatus write(double /*t*/, const Command& c, Applied& a) noexcept override {
    calls.push_back("write");
    last_tau = c.tau;
    a.tension.setZero();
    return StageStatus::kOk;
  }
  StageStatus advance(double /*t*/, double t_next) noexcept override {
    calls.push_back("advance");
    return t_next > fail_after ? StageStatus::kFailed : StageStatus::kOk;
  }
  void stop() noexcept override { calls.push_back("stop"); }
  [[nodiscard]] std::string failureMessage() const override { return "scripted failure"; }

  std::vector<std::string> calls;
  std::vector<double> times;
  VectorX last_tau;
  double fail_after{1e9};
  /// From state_from on, read() reports this state (q, q̇) instead of zero.
  VectorX state_q;
  VectorX state_qdot;
  double state_from{0.0};
  bool real_time{false};
  std::string start_error;

 private:
  const Model& model_;
};

TEST(ClosedLoop, CallsTheBackendInStageOrderAndStopsOnAFailure) {
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=5,kd=0.5");
  f.options.duration = 0.02;
  ClosedLoop loop = f.makeLoop();
  ScriptedBackend b(f.model);
  const LoopResult r = loop.run(b);
  EXPECT_EQ(r.status, LoopStatus::kCompleted);
  const std::vector<std::string> expected{
      "start", "read", "write", "advance", "read", "write", "advance", "read", "write", "stop"};
  EXPECT_EQ(b.calls, expected);
  EXPECT_EQ(b.times, (std::vector<double>{0.0, 0.01, 0.02}));
  EXPECT_EQ(loop.log().rows, 3);
  EXPECT_GT(b.last_tau.norm(), 0.0);  // PD on the error toward 0.2 rad

  f.options.duration = 1.0;
  ClosedLoop longer = f.makeLoop();
  ScriptedBackend failing(f.model);
  failing.fail_after = 0.035;
  const LoopResult rf = longer.run(failing);
  EXPECT_EQ(rf.status, LoopStatus::kBackendFailure);
  EXPECT_EQ(rf.message, "scripted failure");
  EXPECT_EQ(rf.ticks, 4);
  EXPECT_EQ(longer.log().rows, 4);
  EXPECT_EQ(failing.calls.back(), "stop");

  ScriptedBackend refusing(f.model);
  refusing.start_error = "no device on /dev/null";
  const LoopResult rs = longer.run(refusing);
  EXPECT_EQ(rs.status, LoopStatus::kBackendFailure);
  EXPECT_NE(rs.message.find("no device on /dev/null"), std::string::npos);
  EXPECT_EQ(longer.log().rows, 0);
}

// The model's validity domain (docs/model.md §8) stops a run whatever the divergence bounds allow:
// a segment length L0 + δL below L0/10 (here negative), bending beyond a turn, a partly NaN state.
TEST(ClosedLoop, TheValidityDomainStopsTheRunWhateverTheDivergenceBounds) {
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=5,kd=0.5");
  f.options.duration = 0.1;
  f.options.divergence_angle = 1e4;
  f.options.divergence_elongation_fraction = 2.0;  // |δL| <= 0.19 m would pass
  ClosedLoop loop = f.makeLoop();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    Vector3 q;
    Vector3 qdot;
    StateFault fault;
    const char* message;
  };
  const Case cases[] = {
      {Vector3(0.0, 0.0, -0.1),
       Vector3::Zero(),
       StateFault::kTooShort,
       "diverged at t = 0.020 s: S1.dL = -0.1 m: length L0 + δL = -0.005 m of segment S1: expected "
       "0.0095..0.95 m"},
      {Vector3(-4754.0, 0.0, 0.0),
       Vector3::Zero(),
       StateFault::kBending,
       "diverged at t = 0.020 s: S1.dx = -4754 rad: bending |Δ| = 4754 rad of segment S1"},
      {Vector3(nan, 0.0, 0.0),
       Vector3(nan, 0.0, 0.0),
       StateFault::kNotFinite,
       "diverged at t = 0.020 s: S1.dx = nan: expected a finite number [rad]"},
      {Vector3::Zero(),
       Vector3(0.0, std::numeric_limits<double>::infinity(), 0.0),
       StateFault::kNotFinite,
       "velocity of S1.dy = inf"},
  };
  for (const Case& c : cases) {
    ScriptedBackend b(f.model);
    b.state_q = c.q;
    b.state_qdot = c.qdot;
    b.state_from = 0.015;
    const LoopResult r = loop.run(b);
    EXPECT_EQ(r.status, LoopStatus::kDiverged) << c.message;
    EXPECT_EQ(r.state_fault.fault, c.fault) << c.message;
    EXPECT_EQ(r.ticks, 3) << c.message;
    EXPECT_THAT(r.message, ::testing::HasSubstr(c.message));
    EXPECT_THAT(r.message, ::testing::HasSubstr("; state q = (S1.dx "));
  }
}

TEST(SimBackend, RefusesAnInitialStateOutsideTheValidityDomain) {
  const Model m = builtin("sv1");
  SimBackendOptions o;
  o.initial_state = VectorX::Zero(2 * m.nq);
  o.initial_state[2] = -0.2;  // L0 + δL = -0.105 m
  const auto b = SimBackend::create(m, o);
  ASSERT_FALSE(b.hasValue());
  EXPECT_THAT(b.error().message,
              ::testing::HasSubstr("initial state: S1.dL = -0.2 m: length L0 + δL = -0.105 m"));
  o.initial_state[2] = -0.01;
  EXPECT_TRUE(SimBackend::create(m, o).hasValue());
}

TEST(ClosedLoop, AnUnknownStateIsNotADivergence) {
  // Devices know no true state and report it all NaN: the watch leaves it to the estimator.
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=5,kd=0.5");
  f.options.duration = 0.05;
  ClosedLoop loop = f.makeLoop();
  ScriptedBackend b(f.model);
  b.state_q = VectorX::Constant(3, std::numeric_limits<double>::quiet_NaN());
  b.state_qdot = b.state_q;
  const LoopResult r = loop.run(b);
  EXPECT_EQ(r.status, LoopStatus::kCompleted) << r.message;
}

TEST(ClosedLoop, DivergenceMessageNamesTheCoordinateTheBoundAndTheState) {
  // The ideal-torque path with K_P = 1e6 throws S1 around in the first hold (hundreds of rad).
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=1e6,kd=1");
  ClosedLoop loop = f.makeLoop();
  auto backend = f.makeBackend();
  const LoopResult r = loop.run(*backend);
  ASSERT_EQ(r.status, LoopStatus::kDiverged);
  EXPECT_EQ(r.ticks, 2);
  EXPECT_THAT(r.message, ::testing::StartsWith("diverged at t = 0.010 s: S1.dx = "));
  EXPECT_THAT(r.message, ::testing::HasSubstr("expected |Δ| <= 2π"));
  EXPECT_THAT(r.message, ::testing::HasSubstr("; state q = (S1.dx "));
  EXPECT_THAT(r.message, ::testing::HasSubstr("), q̇ = (S1.dx "));
  // Inside the domain, the divergence bound of LoopOptions is named instead.
  Fixture g("sv1", ControlPath::kTorque, {0.0, 0.0, -1.0});
  ClosedLoop shrinking = g.makeLoop();
  auto b = g.makeBackend();
  const LoopResult rs = shrinking.run(*b);
  ASSERT_EQ(rs.status, LoopStatus::kDiverged);
  EXPECT_TRUE(rs.state_fault.ok());
  EXPECT_THAT(rs.message,
              ::testing::HasSubstr(": beyond the divergence bound |S1.dL| <= 0.0475 m"));
}

TEST(ClosedLoop, RealTimeBackendsGetPerTickTiming) {
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=5,kd=0.5");
  f.options.duration = 0.05;
  ClosedLoop loop = f.makeLoop();
  ScriptedBackend b(f.model);
  b.real_time = true;
  ASSERT_EQ(loop.run(b).status, LoopStatus::kCompleted);
  for (int row = 0; row < loop.log().rows; ++row) {
    EXPECT_GE(cell(loop.log(), row, "tick_io_s"), 0.0);
    EXPECT_GE(cell(loop.log(), row, "tick_compute_s"), 0.0);
  }
}

TEST(ClosedLoop, RefusesAbsurdDurations) {
  Fixture f("sv1", ControlPath::kTorque, {0.2, 0.0, 0.0}, "pd", "kp=5,kd=0.5");
  for (double d : {1e17, 4.3e7, -1.0, std::nan("")}) {
    f.options.duration = d;
    auto l = ClosedLoop::create(f.model, f.params, *f.reference, f.options);
    ASSERT_FALSE(l) << d;
    EXPECT_NE(l.error().message.find("duration"), std::string::npos) << l.error().message;
  }
}

TEST(ClosedLoop, ControlPathNames) {
  EXPECT_EQ(*controlPathFromName("torque"), ControlPath::kTorque);
  EXPECT_EQ(*controlPathFromName("stack"), ControlPath::kStack);
  auto bad = controlPathFromName("direct");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "path 'direct': expected torque or stack");
}

}  // namespace
}  // namespace softshape::loop

namespace softshape::loop {
namespace {

/// Drives a SimBackend of sv1 directly with goal currents (no controller): `lsb` on M1 for the
/// first `n_on` ticks, 0 for the next `n_off`; returns its saturation counts.
sim::SaturationCounts saturationOfAConstructedRun(const SimBackendOptions& options,
                                                  int lsb,
                                                  int n_on,
                                                  int n_off) {
  const Model m = builtin("sv1");
  auto backend = SimBackend::create(m, options);
  EXPECT_TRUE(backend);
  EXPECT_TRUE((*backend)->start(m, ControlPath::kStack));
  Command c;
  c.path = ControlPath::kStack;
  c.current_lsb = Eigen::VectorXi::Zero(m.numMotors());
  c.tau = VectorX::Zero(m.nq);
  Applied applied;
  applied.tension = VectorX::Zero(m.numTendons());
  applied.current_a = VectorX::Zero(m.numMotors());
  const double period = 0.01;
  for (int k = 0; k < n_on + n_off; ++k) {
    c.current_lsb[0] = k < n_on ? lsb : 0;
    const double t = k * period;
    EXPECT_EQ((*backend)->write(t, c, applied), StageStatus::kOk);
    EXPECT_EQ((*backend)->advance(t, t + period), StageStatus::kOk);
  }
  return (*backend)->saturation();
}

TEST(SimBackend, CountsTheTicksInWhichAnActuatorLimitBound) {
  // 648 LSB (the Current Limit, 1.74 A) asks for 453 N: the current is at its limit, the tension
  // is capped at the stall torque (340 N), and once T1 moves the torque–speed line lowers it
  // below the stall tension in every interval. Then 5 ticks at 0 LSB: no limit binds.
  const sim::SaturationCounts real = saturationOfAConstructedRun({}, 648, 5, 5);
  EXPECT_EQ(real.current, 5);
  EXPECT_EQ(real.tension, 5);
  EXPECT_EQ(real.speed, 5);
  // 50 LSB (0.35 N·m, 35 N): below the stall torque, and T1 stays far below the speed at which
  // the line falls to 35 N (28 mm/s).
  const sim::SaturationCounts low = saturationOfAConstructedRun({}, 50, 5, 0);
  EXPECT_FALSE(low.any());
  // The ideal actuator: only the device limit is counted.
  SimBackendOptions ideal;
  ideal.plant.torque_limit = false;
  ideal.plant.speed_limit = false;
  const sim::SaturationCounts id = saturationOfAConstructedRun(ideal, 648, 5, 5);
  EXPECT_EQ(id.current, 5);
  EXPECT_EQ(id.tension, 0);
  EXPECT_EQ(id.speed, 0);
}

}  // namespace
}  // namespace softshape::loop
