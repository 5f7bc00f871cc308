// The XH430-W350's limits in the one motor model (docs/actuators.md), against the manufacturer's
// data at the rig's 12 V supply (ROBOTIS e-Manual, XH430-W350 specifications): stall torque
// 3.4 N·m at 1.3 A, no-load speed 30 rpm; at 11.1 V, 3.1 N·m at 1.2 A.
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <numbers>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape {
namespace {

constexpr double kStallTorque = 3.4;                                   // [N·m] at 12 V
constexpr double kStallCurrent = 1.3;                                  // [A] at 12 V
constexpr double kNoLoadSpeed = 30.0 * 2.0 * std::numbers::pi / 60.0;  // 30 rpm [rad/s]

/// The motor of the built-in robot files (robots/sv1.yaml, robots/sv2.yaml).
MotorModel robotFileMotor(const char* robot) {
  const Model model = buildModel(loadRobot(robot).value()).value();
  return model.motors.front();
}

TEST(ActuatorLimits, TheRobotFilesCarryTheDatasheetValuesAt12V) {
  for (const char* robot : {"sv1", "sv2"}) {
    const Model model = buildModel(loadRobot(robot).value()).value();
    for (const MotorModel& m : model.motors) {
      EXPECT_DOUBLE_EQ(m.stall_torque, kStallTorque) << robot << " " << m.name;
      EXPECT_NEAR(m.speed_limit, kNoLoadSpeed, 1e-12) << robot << " " << m.name;
      EXPECT_DOUBLE_EQ(m.torque_constant, 2.6) << robot << " " << m.name;
      EXPECT_DOUBLE_EQ(m.spool_radius, 0.010) << robot << " " << m.name;
      EXPECT_EQ(m.current_limit, 648) << robot << " " << m.name;
    }
  }
}

TEST(ActuatorLimits, CurrentToTorqueMatchesTheStallPoints) {
  const MotorModel m = robotFileMotor("sv1");
  // 12 V: 1.3 A → 3.4 N·m (the linear constant 2.6 N·m/A gives 3.38 N·m, −0.6 %).
  EXPECT_NEAR(outputTorqueFromCurrent(m, kStallCurrent), kStallTorque, 0.01 * kStallTorque);
  // 11.1 V: 1.2 A → 3.1 N·m (model 3.12 N·m, +0.6 %): the same current–torque relation.
  EXPECT_NEAR(outputTorqueFromCurrent(m, 1.2), 3.1, 0.01 * 3.1);
  // Linear below stall, through the origin, odd.
  EXPECT_DOUBLE_EQ(outputTorqueFromCurrent(m, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(outputTorqueFromCurrent(m, 0.5), 1.3);
  EXPECT_DOUBLE_EQ(outputTorqueFromCurrent(m, -0.5), -1.3);
  EXPECT_EQ(outputTorqueFromCurrent(m, std::numeric_limits<double>::quiet_NaN()), 0.0);
}

TEST(ActuatorLimits, StallTorqueCapsTheTorqueOfTheDeviceCurrentLimit) {
  const MotorModel m = robotFileMotor("sv1");
  const double limit_a = m.current_limit * m.current_unit;  // 648 LSB = 1.743 A
  EXPECT_GT(limit_a * m.torque_constant, kStallTorque);     // 4.53 N·m: above the stall torque
  EXPECT_DOUBLE_EQ(peakTorque(m), kStallTorque);
  EXPECT_DOUBLE_EQ(outputTorqueFromCurrent(m, limit_a), kStallTorque);
  EXPECT_DOUBLE_EQ(outputTorqueFromCurrent(m, -limit_a), -kStallTorque);
  // Without a stall torque the peak is the device limit's torque.
  MotorModel ideal = m;
  ideal.stall_torque = 0.0;
  EXPECT_DOUBLE_EQ(peakTorque(ideal), limit_a * m.torque_constant);
}

TEST(ActuatorLimits, TorqueSpeedLineRunsFromStallTorqueToNoLoadSpeed) {
  const MotorModel m = robotFileMotor("sv1");
  EXPECT_DOUBLE_EQ(availableTorque(m, 0.0), kStallTorque);
  EXPECT_NEAR(availableTorque(m, kNoLoadSpeed), 0.0, 1e-12);
  EXPECT_NEAR(availableTorque(m, 0.5 * kNoLoadSpeed), 0.5 * kStallTorque, 1e-12);
  EXPECT_NEAR(availableTorque(m, 0.25 * kNoLoadSpeed), 0.75 * kStallTorque, 1e-12);
  EXPECT_EQ(availableTorque(m, 2.0 * kNoLoadSpeed), 0.0);
  // Unwinding (the tendon pulls the spool back) is not limited by the line.
  EXPECT_DOUBLE_EQ(availableTorque(m, -kNoLoadSpeed), kStallTorque);
  // Tendon terms on the 10 mm spool: 340 N at rest, 0 at 31.4 mm/s, 170 N at 15.7 mm/s.
  const double s0 = m.spool_radius * kNoLoadSpeed;
  EXPECT_NEAR(s0, 0.0314159, 1e-6);
  EXPECT_NEAR(availableTension(m, 0.0), 340.0, 1e-9);
  EXPECT_NEAR(availableTension(m, 0.5 * s0), 170.0, 1e-9);
  EXPECT_NEAR(availableTension(m, s0), 0.0, 1e-9);
  // No speed limit: the peak at every speed.
  MotorModel unlimited = m;
  unlimited.speed_limit = 0.0;
  EXPECT_DOUBLE_EQ(availableTorque(unlimited, 10.0 * kNoLoadSpeed), kStallTorque);
}

}  // namespace
}  // namespace softshape
