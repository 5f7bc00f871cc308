#include "softshape/rig/rig_config.hpp"

#include <gtest/gtest.h>

#include "softshape/model/robot_file.hpp"

namespace softshape::rig {
namespace {

Model sv2() {
  return buildModel(loadRobot("sv2").value()).value();
}

const char* kGood = R"(
bus: {port: /dev/ttyUSB0, baud: 4000000, return_delay_time: 0, current_limit: 600}
motors:
  - {name: M2, id: 12}
  - {name: M1, id: 11}
  - {name: M3, id: 13}
  - {name: M4, id: 14}
imus:
  - {name: imu_S2, port: /dev/ttyUSB2, mount: [0, 0, 0, 1]}
  - {name: imu_S1, port: /dev/ttyUSB1}
loop: {rate: 200, sched_fifo_priority: 50, lock_memory: true}
safety: {max_current: 1.2, max_sensor_age: 0.03, ramp_down_ticks: 5}
)";

TEST(RigConfig, ParsesAndOrdersByTheRobotFile) {
  const Model model = sv2();
  auto c = parseRigYaml(kGood, model);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->bus_port, "/dev/ttyUSB0");
  EXPECT_EQ(c->current_limit_lsb, 600);
  ASSERT_EQ(c->motors.size(), 4u);
  EXPECT_EQ(c->motors[0].name, "M1");
  EXPECT_EQ(c->motors[0].id, 11);
  EXPECT_EQ(c->motors[1].id, 12);
  ASSERT_EQ(c->imus.size(), 2u);
  EXPECT_EQ(c->imus[0].port, "/dev/ttyUSB1");
  EXPECT_FALSE(c->imus[0].mount.has_value());
  ASSERT_TRUE(c->imus[1].mount.has_value());
  EXPECT_NEAR(c->imus[1].mount->z(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(c->rate_hz, 200.0);
  EXPECT_EQ(c->sched_fifo_priority, 50);
  EXPECT_TRUE(c->lock_memory);
  EXPECT_DOUBLE_EQ(c->safety.max_current_a, 1.2);
  EXPECT_EQ(c->safety.ramp_down_ticks, 5u);
}

void expectError(const std::string& yaml, const std::string& needle) {
  const Model model = sv2();
  auto c = parseRigYaml(yaml, model, "rig.yaml");
  ASSERT_FALSE(c) << "accepted: " << yaml;
  EXPECT_NE(c.error().message.find(needle), std::string::npos) << c.error().message;
  EXPECT_NE(c.error().message.find("rig.yaml"), std::string::npos) << c.error().message;
}

TEST(RigConfig, RejectsBadFieldsWithTheirNames) {
  const std::string motors =
      "motors: [{name: M1, id: 1}, {name: M2, id: 2}, {name: M3, id: 3}, {name: M4, id: 4}]\n";
  const std::string imus = "imus: [{name: imu_S1, port: /a}, {name: imu_S2, port: /b}]\n";
  expectError("motors: []\n", "bus");
  expectError("bus: {baud: 1000000}\n" + motors + imus, "bus.port");
  expectError("bus: {port: /x, baud: 10}\n" + motors + imus, "bus.baud");
  expectError("bus: {port: /x}\nmotors: [{name: M1, id: 1}]\n" + imus, "'M2' is not listed");
  expectError("bus: {port: /x}\nmotors: [{name: M9, id: 1}]\n" + imus, "motors[0].name");
  expectError(
      "bus: {port: /x}\nmotors: [{name: M1, id: 1}, {name: M2, id: 1}, {name: M3, id: 3}, "
      "{name: M4, id: 4}]\n" +
          imus,
      "duplicate ID");
  expectError(
      "bus: {port: /x}\nmotors: [{name: M1, id: 1, sign: -1}, {name: M2, id: 2}, "
      "{name: M3, id: 3}, {name: M4, id: 4}]\n" +
          imus,
      "motors[0].sign: not a rig setting: the sign between device current and tendon pull is the "
      "robot file's motors[].direction");
  expectError("bus: {port: /x}\n" + motors +
                  "imus: [{name: imu_S1, port: /a, mount: [1, 1, 0, 0]}, "
                  "{name: imu_S2, port: /b}]\n",
              "imus[0].mount");
  expectError("bus: {port: /x}\n" + motors + imus + "loop: {rate: 5000}\n", "loop.rate");
  expectError("bus: {port: /x}\n" + motors + imus + "safety: {max_sensr_age: 1}\n", "unknown key");
  expectError("bus: {port: /x}\n" + motors + imus + "safety: {max_sensr_age: 1}\n",
              "safety.max_sensr_age: unknown key: expected one of");
  expectError("bus: {port: /x}\n" + motors + imus + "safety: {max_sensr_age: 1}\n",
              "(did you mean 'max_sensor_age'?)");
  expectError("bus: [\n", "YAML syntax");
}

}  // namespace
}  // namespace softshape::rig

namespace softshape::rig {
namespace {

TEST(RigConfig, TheExampleFileParses) {
  const Model model = buildModel(loadRobot("sv2").value()).value();
  auto c = loadRigFile("config/rig.example.yaml", model);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->bus_baud, 4'000'000u);
  EXPECT_EQ(c->motors.size(), 4u);
  EXPECT_EQ(c->imus.size(), 2u);
  EXPECT_EQ(c->safety.ramp_down_ticks, 10u);
  EXPECT_FALSE(loadRigFile("config/no_such_rig.yaml", model));
}

}  // namespace
}  // namespace softshape::rig
