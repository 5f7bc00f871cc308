#include <chrono>
#include <cmath>
#include <gtest/gtest.h>
#include <utility>

#include "softshape/hw/bno055/bno055.hpp"
#include "softshape/hw/dynamixel/dynamixel_bus.hpp"
#include "softshape/hw/dynamixel/xh430.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/sensing/encoders.hpp"
#include "softshape/twin/digital_twin_devices.hpp"
#include "softshape/twin/simulated_robot.hpp"

namespace softshape::twin {
namespace {

Model sv2() {
  return buildModel(loadRobot("sv2").value()).value();
}

TEST(SimulatedRobot, StartsStraightWithIdentityImusAndEncoderZero) {
  const Model model = sv2();
  SimulatedRobotOptions o;
  o.motor_zero_angle = 1.25;
  SimulatedRobot robot(model, o);
  ASSERT_EQ(robot.motorCount(), 4u);
  ASSERT_EQ(robot.imuCount(), 2u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(robot.motorSample(k).angle_rad, 1.25, 1e-12);
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_NEAR(robot.imuOrientation(k).angularDistance(Quaternion::Identity()), 0.0, 1e-12);
}

TEST(SimulatedRobot, AReversedMotorWindsWithNegativeCurrent) {
  // The robot file's motors[].direction is the only sign between device current and tendon pull.
  RobotDescription d = loadRobot("sv2").value();
  d.motors[0].direction = -1;
  const Model model = buildModel(d).value();
  const auto settle = [&model](double current) {
    SimulatedRobotOptions o;
    o.lockstep = true;
    SimulatedRobot robot(model, o);
    robot.setCommandedCurrent(0, current);  // motor M1 on T1 at (+d, +d)
    robot.stepTo(0.5);
    EXPECT_NEAR(robot.motorSample(0).current_a, current, 1e-12);
    return std::make_pair(VectorX(robot.configuration()), robot.motorSample(0).angle_rad);
  };
  const auto [q_rest, angle_rest] = settle(0.0);  // gravity alone
  const auto [q_wind, angle_wind] = settle(-0.05);
  const auto [q_unwind, angle_unwind] = settle(0.05);
  EXPECT_GT(q_wind[0] - q_rest[0], 0.01);  // winds: S1 bends toward the tendon
  EXPECT_NEAR(q_wind[0], q_wind[1], 1e-6);
  EXPECT_LT(angle_wind, angle_rest);  // the reversed shaft turns negative as it winds
  EXPECT_NEAR((q_unwind - q_rest).norm(), 0.0, 1e-12);  // unwinds: slack, as with no current
  EXPECT_EQ(angle_unwind, angle_rest);
}

TEST(SimulatedRobot, LockstepIgnoresEmulatorTimeAndCurrentBendsTowardTheTendon) {
  const Model model = sv2();
  SimulatedRobotOptions o;
  o.lockstep = true;
  SimulatedRobot robot(model, o);
  robot.setCommandedCurrent(0, 0.05);  // T1 at (+d, +d)
  robot.advanceTo(0.5);
  EXPECT_EQ(robot.time(), 0.0);
  robot.stepTo(0.5);
  EXPECT_DOUBLE_EQ(robot.time(), 0.5);
  const VectorX q = robot.configuration();
  // Pulling the tendon at (+d, +d) bends S1 toward +x and +y: Δx, Δy > 0 and equal by symmetry.
  EXPECT_GT(q[0], 0.01);
  EXPECT_NEAR(q[0], q[1], 1e-6);
  // The shaft angles are the tendon-length inverse of the configuration.
  TendonEncoderMap enc(model);
  VectorX angles(4);
  enc.motorAnglesFromConfiguration(q, angles);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_NEAR(robot.motorSample(k).angle_rad, angles[static_cast<Index>(k)], 1e-12);
  // Motor 1 winds (positive angle change), the opposite tendon T4 pays out.
  EXPECT_GT(robot.motorSample(0).angle_rad, 0.0);
  EXPECT_LT(robot.motorSample(3).angle_rad, 0.0);
  EXPECT_NEAR(robot.motorSample(0).current_a, 0.05, 1e-12);
  // The S1 IMU rotates by the bending angle.
  const double bend = std::hypot(q[0], q[1]);
  EXPECT_NEAR(robot.imuOrientation(0).angularDistance(Quaternion::Identity()), bend, 1e-9);
}

TEST(SimulatedRobot, FrozenKeepsTheStateWhileTimeRuns) {
  const Model model = sv2();
  SimulatedRobot robot(model);
  robot.setFrozen(true);
  robot.setCommandedCurrent(1, 1.0);
  robot.advanceTo(0.3);
  EXPECT_DOUBLE_EQ(robot.time(), 0.3);
  EXPECT_EQ(robot.configuration().norm(), 0.0);
  robot.setFrozen(false);
  robot.advanceTo(0.4);
  EXPECT_GT(robot.configuration().norm(), 0.0);
}

TEST(DigitalTwinDevices, DriversTalkToTheEmulatorsOverPtys) {
  const Model model = sv2();
  FakeClock clock;
  DigitalTwinOptions o;
  o.robot.lockstep = true;
  o.robot.motor_zero_angle = 0.5;
  o.bus.wire_baud = 1'000'000;
  o.imu.model_wire_time = false;
  auto devices = DigitalTwinDevices::create(model, clock, o);
  ASSERT_TRUE(devices) << devices.error().message;
  const DigitalTwinPaths paths = (*devices)->paths();
  ASSERT_EQ(paths.imus.size(), 2u);

  auto port = hw::PosixSerialPort::open(paths.bus, 1'000'000);
  ASSERT_TRUE(port) << port.error().message;
  hw::DynamixelBusOptions bus_options;
  bus_options.ids = {1, 2, 3, 4};
  bus_options.reply_timeout = std::chrono::milliseconds(100);  // shared, loaded test machines
  hw::DynamixelBus bus(**port, bus_options);
  ASSERT_TRUE(bus.checkAndConfigure({}).isOk());
  ASSERT_EQ(bus.syncReadState(), hw::IoStatus::kOk);
  for (const auto& s : bus.states()) EXPECT_NEAR(s.position_rad, 0.5, hw::xh430::kRadiansPerPulse);

  // A goal current written to the bus reaches the simulated robot.
  const std::int16_t goal[4] = {100, 0, 0, 0};
  ASSERT_EQ(bus.syncWriteGoalCurrents(goal), hw::IoStatus::kOk);
  ASSERT_EQ(bus.syncReadState(), hw::IoStatus::kOk);  // round trip: the write was processed
  EXPECT_NEAR((*devices)->robot().motorSample(0).current_a, 100 * 2.69e-3, 1e-9);
  EXPECT_EQ(bus.states()[0].current_lsb, 100);

  auto imu_port = hw::PosixSerialPort::open(paths.imus[0], 115200);
  ASSERT_TRUE(imu_port);
  hw::Bno055Config imu_config;
  imu_config.reply_timeout = std::chrono::milliseconds(100);
  hw::Bno055 imu(**imu_port, clock, imu_config);
  ASSERT_TRUE(imu.setup().isOk());
  const hw::QuaternionReading r = imu.readQuaternion();
  ASSERT_TRUE(r.status == hw::IoStatus::kOk || r.status == hw::IoStatus::kStale);
  EXPECT_NEAR(r.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-3);
}

}  // namespace
}  // namespace softshape::twin
