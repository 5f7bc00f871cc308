#include "softshape/rt/safety_supervisor.hpp"

#include <array>
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <string>
#include <vector>

#include "softshape_testing.hpp"

namespace softshape::rt {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SafetyConfig sampleConfig() {
  SafetyConfig c;
  c.max_abs_current = {1.0, 1.0, 1.2, 0.8};  // [A]
  c.min_tension = {0.5, 0.5, 0.5, 0.5};      // [N]
  c.max_tension = {20.0, 20.0, 25.0, 20.0};
  // Two boxes on (Δx, Δy, δL): a central one and a wider one for small elongations.
  c.workspace = {BoundBox{{-0.5, -0.5, -0.01}, {0.5, 0.5, 0.01}},
                 BoundBox{{-1.0, -1.0, -0.002}, {1.0, 1.0, 0.002}}};
  c.max_sensor_age = {0.05, 0.05};  // [s]
  c.max_consecutive_bus_errors = 2;
  return c;
}

/// Nominal inputs (all within limits) that a test modifies.
struct Inputs {
  std::array<double, 4> current{0.1, -0.2, 0.3, 0.0};
  std::array<double, 4> tension{2.0, 3.0, 4.0, 5.0};
  std::array<double, 3> q{0.1, -0.1, 0.0};
  std::array<double, 2> age{0.01, 0.02};
  bool bus_error{false};

  [[nodiscard]] SafetyInputs view() const {
    SafetyInputs in;
    in.motor_current = current;
    in.tendon_tension = tension;
    in.q = q;
    in.sensor_age = age;
    in.bus_error = bus_error;
    return in;
  }
};

void expectFinding(const SafetyVerdict& v,
                   SafetyAction action,
                   SafetyReason reason,
                   SafetyChannelGroup group,
                   std::size_t channel) {
  EXPECT_EQ(v.action, action) << describe(v);
  EXPECT_EQ(v.reason, reason) << describe(v);
  EXPECT_EQ(v.group, group) << describe(v);
  EXPECT_EQ(v.channel, channel) << describe(v);
}

TEST(SafetySupervisor, NominalInputsAreOk) {
  SafetySupervisor sup(sampleConfig());
  const Inputs in;
  for (int i = 0; i < 10; ++i) {
    const SafetyVerdict v = sup.check(in.view());
    expectFinding(v, SafetyAction::kOk, SafetyReason::kNone, SafetyChannelGroup::kNone, kNoChannel);
  }
  EXPECT_FALSE(sup.faulted());
  EXPECT_EQ(sup.coordinateCount(), 3U);
}

TEST(SafetySupervisor, CurrentAboveItsLimitIsClampedWithoutLatching) {
  SafetySupervisor sup(sampleConfig());
  Inputs in;
  in.current[3] = -0.9;  // limit 0.8
  const SafetyVerdict v = sup.check(in.view());
  expectFinding(
      v, SafetyAction::kClampCommands, SafetyReason::kCurrentLimit, SafetyChannelGroup::kMotor, 3);
  EXPECT_DOUBLE_EQ(v.value, -0.9);
  EXPECT_DOUBLE_EQ(v.limit, 0.8);
  EXPECT_FALSE(v.latched);
  std::array<double, 4> cmd{1.5, -0.2, kNaN, -0.9};
  sup.apply(v, cmd);
  EXPECT_EQ(cmd, (std::array<double, 4>{1.0, -0.2, 0.0, -0.8}));
  EXPECT_FALSE(sup.faulted());
  in.current[3] = 0.8;  // exactly at the limit: allowed
  EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
}

TEST(SafetySupervisor, TensionOutsideItsRangeRampsDown) {
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.tension[1] = 0.4;
    const SafetyVerdict v = sup.check(in.view());
    expectFinding(
        v, SafetyAction::kRampDown, SafetyReason::kTensionBelowMin, SafetyChannelGroup::kTendon, 1);
    EXPECT_DOUBLE_EQ(v.limit, 0.5);
    EXPECT_TRUE(v.latched);
  }
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.tension[2] = 25.5;
    const SafetyVerdict v = sup.check(in.view());
    expectFinding(
        v, SafetyAction::kRampDown, SafetyReason::kTensionAboveMax, SafetyChannelGroup::kTendon, 2);
    EXPECT_DOUBLE_EQ(v.limit, 25.0);
  }
}

TEST(SafetySupervisor, WorkspaceIsTheUnionOfTheBoxes) {
  SafetySupervisor sup(sampleConfig());
  Inputs in;
  in.q = {0.8, 0.0, 0.001};  // only in the second box
  EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
  in.q = {0.3, 0.3, 0.005};  // only in the first box
  EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
  in.q = {0.8, 0.0, 0.005};  // in neither: Δx leaves the first box
  const SafetyVerdict v = sup.check(in.view());
  expectFinding(
      v, SafetyAction::kRampDown, SafetyReason::kWorkspace, SafetyChannelGroup::kCoordinate, 0);
  EXPECT_DOUBLE_EQ(v.value, 0.8);
  EXPECT_DOUBLE_EQ(v.limit, 0.5);
}

TEST(SafetySupervisor, StaleAndMissingSensorsTripTheWatchdog) {
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.age[1] = 0.05;  // at the limit: still fresh
    EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
    in.age[1] = 0.051;
    const SafetyVerdict v = sup.check(in.view());
    expectFinding(
        v, SafetyAction::kRampDown, SafetyReason::kSensorStale, SafetyChannelGroup::kSensor, 1);
    EXPECT_EQ(describe(v), "ramp down: stale sensor (sensor 1, value 0.051, limit 0.05) [latched]");
  }
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.age[0] = kInf;  // never received
    expectFinding(sup.check(in.view()),
                  SafetyAction::kTorqueOff,
                  SafetyReason::kSensorMissing,
                  SafetyChannelGroup::kSensor,
                  0);
  }
}

TEST(SafetySupervisor, OnlyConsecutiveBusErrorsBeyondTheLimitFault) {
  SafetySupervisor sup(sampleConfig());  // two in a row tolerated
  Inputs in;
  for (const bool err : {true, true, false, true, true, false, true}) {
    in.bus_error = err;
    EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
  }
  EXPECT_EQ(sup.consecutiveBusErrors(), 1U);
  in.bus_error = true;
  EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
  const SafetyVerdict v = sup.check(in.view());  // third in a row
  expectFinding(
      v, SafetyAction::kTorqueOff, SafetyReason::kBusErrors, SafetyChannelGroup::kBus, kNoChannel);
  EXPECT_DOUBLE_EQ(v.value, 3.0);
}

TEST(SafetySupervisor, NonFiniteInputsTurnTorqueOff) {
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.current[2] = kNaN;
    expectFinding(sup.check(in.view()),
                  SafetyAction::kTorqueOff,
                  SafetyReason::kNonFinite,
                  SafetyChannelGroup::kMotor,
                  2);
  }
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.tension[0] = -kInf;
    expectFinding(sup.check(in.view()),
                  SafetyAction::kTorqueOff,
                  SafetyReason::kNonFinite,
                  SafetyChannelGroup::kTendon,
                  0);
  }
  {
    SafetySupervisor sup(sampleConfig());
    Inputs in;
    in.q[2] = kNaN;
    expectFinding(sup.check(in.view()),
                  SafetyAction::kTorqueOff,
                  SafetyReason::kNonFinite,
                  SafetyChannelGroup::kCoordinate,
                  2);
  }
}

TEST(SafetySupervisor, WrongInputSizesTurnTorqueOff) {
  SafetySupervisor sup(sampleConfig());
  Inputs in;
  SafetyInputs view = in.view();
  view.tendon_tension = view.tendon_tension.first(3);
  const SafetyVerdict v = sup.check(view);
  expectFinding(v,
                SafetyAction::kTorqueOff,
                SafetyReason::kInputSize,
                SafetyChannelGroup::kTendon,
                kNoChannel);
  EXPECT_DOUBLE_EQ(v.value, 3.0);
  EXPECT_DOUBLE_EQ(v.limit, 4.0);
}

TEST(SafetySupervisor, TheWorstFindingOfATickWins) {
  SafetySupervisor sup(sampleConfig());
  Inputs in;
  in.current[0] = 2.0;  // clamp
  in.age[0] = 0.2;      // ramp down
  in.tension[3] = 0.1;  // ramp down too, but found before the sensor: first of equal severity wins
  expectFinding(sup.check(in.view()),
                SafetyAction::kRampDown,
                SafetyReason::kTensionBelowMin,
                SafetyChannelGroup::kTendon,
                3);
}

TEST(SafetySupervisor, FaultsLatchUntilResetAndOnlyEscalate) {
  SafetyConfig c = sampleConfig();
  c.ramp_down_ticks = 50;  // keep the ramp running through this test
  SafetySupervisor sup(c);
  Inputs bad;
  bad.q = {0.0, 0.9, 0.005};  // Δy leaves the first box, δL the second
  const SafetyVerdict first = sup.check(bad.view());
  expectFinding(
      first, SafetyAction::kRampDown, SafetyReason::kWorkspace, SafetyChannelGroup::kCoordinate, 1);
  // Back to nominal: the fault stays.
  Inputs good;
  const SafetyVerdict later = sup.check(good.view());
  expectFinding(
      later, SafetyAction::kRampDown, SafetyReason::kWorkspace, SafetyChannelGroup::kCoordinate, 1);
  EXPECT_TRUE(later.latched);
  EXPECT_TRUE(sup.faulted());
  // A lesser finding (clamp) does not replace it; a worse one (torque off) does.
  Inputs clamp = good;
  clamp.current[1] = 5.0;
  EXPECT_EQ(sup.check(clamp.view()).reason, SafetyReason::kWorkspace);
  Inputs missing = good;
  missing.age[1] = kInf;
  expectFinding(sup.check(missing.view()),
                SafetyAction::kTorqueOff,
                SafetyReason::kSensorMissing,
                SafetyChannelGroup::kSensor,
                1);
  expectFinding(sup.check(good.view()),
                SafetyAction::kTorqueOff,
                SafetyReason::kSensorMissing,
                SafetyChannelGroup::kSensor,
                1);
  EXPECT_EQ(sup.latchedFault().reason, SafetyReason::kSensorMissing);
  sup.reset();
  EXPECT_FALSE(sup.faulted());
  const SafetyVerdict after = sup.check(good.view());
  EXPECT_EQ(after.action, SafetyAction::kOk);
  EXPECT_FALSE(after.latched);
  // reset() also clears the bus-error count.
  Inputs bus = good;
  bus.bus_error = true;
  (void)sup.check(bus.view());
  (void)sup.check(bus.view());
  sup.reset();
  EXPECT_EQ(sup.consecutiveBusErrors(), 0U);
  EXPECT_EQ(sup.check(bus.view()).action, SafetyAction::kOk);
}

TEST(SafetySupervisor, DefaultRampDownZeroesWithinOneTickThenTurnsTorqueOff) {
  SafetySupervisor sup(sampleConfig());
  Inputs in;
  in.age[0] = 1.0;
  const SafetyVerdict v = sup.check(in.view());
  ASSERT_EQ(v.action, SafetyAction::kRampDown);
  std::array<double, 4> cmd{0.5, -0.5, 0.2, 0.1};
  sup.apply(v, cmd);
  EXPECT_EQ(cmd, (std::array<double, 4>{0.0, 0.0, 0.0, 0.0}));
  const SafetyVerdict next = sup.check(Inputs{}.view());
  EXPECT_EQ(next.action, SafetyAction::kTorqueOff);
  EXPECT_EQ(next.reason, SafetyReason::kSensorStale);
  std::array<double, 4> cmd2{0.3, 0.3, 0.3, 0.3};
  sup.apply(next, cmd2);
  EXPECT_EQ(cmd2, (std::array<double, 4>{0.0, 0.0, 0.0, 0.0}));
}

TEST(SafetySupervisor, RampDownScalesTheCapturedCommandsLinearlyToZero) {
  SafetyConfig c = sampleConfig();
  c.ramp_down_ticks = 4;
  SafetySupervisor sup(c);
  Inputs in;
  in.tension[0] = 30.0;
  const std::array<double, 4> at_fault{0.8, -0.4, 2.0, 0.0};  // 2.0 A is clamped to 1.2 A
  const std::array<double, 5> factors{0.75, 0.5, 0.25, 0.0, 0.0};
  for (int k = 0; k < 5; ++k) {
    const SafetyVerdict v = sup.check(k == 0 ? in.view() : Inputs{}.view());
    EXPECT_EQ(v.action, k < 4 ? SafetyAction::kRampDown : SafetyAction::kTorqueOff) << k;
    // After the fault tick the controller's output is ignored: the ramp follows the captured
    // values.
    std::array<double, 4> cmd = k == 0 ? at_fault : std::array<double, 4>{0.7, 0.7, 0.7, 0.7};
    sup.apply(v, cmd);
    const double f = factors[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(cmd[0], 0.8 * f) << k;
    EXPECT_DOUBLE_EQ(cmd[1], -0.4 * f) << k;
    EXPECT_DOUBLE_EQ(cmd[2], 1.2 * f) << k;
    EXPECT_DOUBLE_EQ(cmd[3], 0.0) << k;
  }
}

TEST(SafetySupervisor, ThePolicyChoosesTheActionPerReason) {
  SafetyConfig c = sampleConfig();
  c.policy.current_limit = SafetyAction::kRampDown;
  c.policy.workspace = SafetyAction::kTorqueOff;
  c.policy.sensor_stale = SafetyAction::kOk;  // ignore staleness (missing data still counts)
  {
    SafetySupervisor sup(c);
    Inputs in;
    in.current[0] = 1.1;
    const SafetyVerdict v = sup.check(in.view());
    EXPECT_EQ(v.action, SafetyAction::kRampDown);
    EXPECT_TRUE(sup.faulted());  // now a latched fault
  }
  {
    SafetySupervisor sup(c);
    Inputs in;
    in.q = {2.0, 0.0, 0.0};
    EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kTorqueOff);
  }
  {
    SafetySupervisor sup(c);
    Inputs in;
    in.age = {10.0, 10.0};
    EXPECT_EQ(sup.check(in.view()).action, SafetyAction::kOk);
  }
  EXPECT_EQ(SafetyPolicy{}.actionFor(SafetyReason::kNonFinite), SafetyAction::kTorqueOff);
  EXPECT_EQ(SafetyPolicy{}.actionFor(SafetyReason::kInputSize), SafetyAction::kTorqueOff);
  EXPECT_EQ(SafetyPolicy{}.actionFor(SafetyReason::kNone), SafetyAction::kOk);
}

TEST(SafetySupervisor, NoWorkspaceBoxesMeansQIsNotNeeded) {
  SafetyConfig c = sampleConfig();
  c.workspace.clear();
  SafetySupervisor sup(c);
  Inputs in;
  SafetyInputs view = in.view();
  view.q = {};
  EXPECT_EQ(sup.check(view).action, SafetyAction::kOk);
}

void expectRejected(const SafetyConfig& c, const std::string& fragment) {
  const Status s = validateSafetyConfig(c);
  ASSERT_FALSE(s.isOk()) << fragment;
  EXPECT_NE(s.message().find(fragment), std::string::npos) << s.message();
  EXPECT_THROW(SafetySupervisor{c}, SetupError);
}

TEST(SafetySupervisor, InvalidConfigurationsAreRejectedWithTheField) {
  EXPECT_TRUE(validateSafetyConfig(sampleConfig()).isOk());
  SafetyConfig c = sampleConfig();
  c.max_abs_current[2] = -1.0;
  expectRejected(c, "SafetyConfig.max_abs_current[2] = -1 [A]");
  c = sampleConfig();
  c.min_tension[1] = 30.0;
  expectRejected(c, "SafetyConfig.min_tension[1] = 30 [N]");
  c = sampleConfig();
  c.max_tension.pop_back();
  expectRejected(c, "min_tension has 4 entries but max_tension has 3");
  c = sampleConfig();
  c.workspace[1].upper.pop_back();
  expectRejected(c, "SafetyConfig.workspace[1] has 3 lower and 2 upper");
  c = sampleConfig();
  c.workspace[0].lower[2] = kNaN;
  expectRejected(c, "SafetyConfig.workspace[0] coordinate 2");
  c = sampleConfig();
  c.max_sensor_age[0] = 0.0;
  expectRejected(c, "SafetyConfig.max_sensor_age[0] = 0 [s]");
  c = sampleConfig();
  c.ramp_down_ticks = 0;
  expectRejected(c, "ramp_down_ticks = 0");
}

TEST(SafetySupervisor, CheckAndApplyDoNotAllocate) {
  SafetyConfig c = sampleConfig();
  c.ramp_down_ticks = 3;
  SafetySupervisor sup(c);
  Inputs in;
  std::array<double, 4> cmd{};
  testing::AllocationCounter allocations;
  for (int k = 0; k < 1000; ++k) {
    in.current[0] = (k % 5 == 0) ? 3.0 : 0.1;
    in.age[1] = (k % 97 == 96) ? 1.0 : 0.01;
    in.bus_error = (k % 11) < 4;
    const SafetyVerdict v = sup.check(in.view());
    cmd = {0.1, 0.2, 0.3, 0.4};
    sup.apply(v, cmd);
    if (v.action == SafetyAction::kTorqueOff) sup.reset();
  }
  EXPECT_EQ(allocations.count(), 0U);
}

}  // namespace
}  // namespace softshape::rt
