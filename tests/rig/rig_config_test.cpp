#include "softshape/rig/rig_config.hpp"

#include <gtest/gtest.h>

#include "softshape/model/robot_file.hpp"

namespace softshape::rig {
namespace {

const Model& sv2() {
  static const Model model = buildModel(loadRobot("sv2").value()).value();
  return model;
}

const char* kGood = R"(
bus: {port: /dev/ttyUSB0, baud: 4000000, return_delay_time: 4 us, current_limit_lsb: 600,
      reply_timeout: 2.5 ms}
motors:
  - {name: M2, id: 12}
  - {name: M1, id: 11}
  - {name: M3, id: 13}
  - {name: M4, id: 14}
imus:
  - {name: imu_S2, port: /dev/ttyUSB2, mount: [0, 0, 0, 1]}
  - {name: imu_S1, port: /dev/ttyUSB1}
imu_reply_timeout: 20 ms
loop: {rate: 200 Hz, sched_fifo_priority: 50, lock_memory: true}
safety: {max_current: 1200 mA, max_sensor_age: 30 ms, ramp_down_ticks: 5,
         max_consecutive_bus_errors: 0, bending_margin: 5 deg, elongation_margin: 2 mm}
)";

TEST(RigConfig, ParsesAndOrdersByTheRobotFile) {
  auto c = parseRigYaml(kGood, sv2());
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->bus_port, "/dev/ttyUSB0");
  EXPECT_EQ(c->current_limit_lsb, 600);
  EXPECT_EQ(c->return_delay_time, 2);  // 4 µs in steps of 2 µs
  EXPECT_DOUBLE_EQ(c->reply_timeout_ms, 2.5);
  ASSERT_EQ(c->motors.size(), 4u);
  EXPECT_EQ(c->motors[0].name, "M1");
  EXPECT_EQ(c->motors[0].id, 11);
  EXPECT_EQ(c->motors[1].id, 12);
  ASSERT_EQ(c->imus.size(), 2u);
  EXPECT_EQ(c->imus[0].port, "/dev/ttyUSB1");
  EXPECT_FALSE(c->imus[0].mount.has_value());
  ASSERT_TRUE(c->imus[1].mount.has_value());
  EXPECT_NEAR(c->imus[1].mount->z(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(c->imu_reply_timeout_ms, 20.0);
  EXPECT_DOUBLE_EQ(c->rate_hz, 200.0);
  EXPECT_EQ(c->sched_fifo_priority, 50);
  EXPECT_TRUE(c->lock_memory);
  EXPECT_DOUBLE_EQ(c->safety.max_current_a, 1.2);
  EXPECT_DOUBLE_EQ(c->safety.max_sensor_age_s, 0.03);
  EXPECT_EQ(c->safety.ramp_down_ticks, 5u);
  EXPECT_EQ(c->safety.max_consecutive_bus_errors, 0u);
  EXPECT_NEAR(c->safety.workspace_margin_rad, 5.0 * M_PI / 180.0, 1e-15);
  EXPECT_DOUBLE_EQ(c->safety.workspace_margin_m, 0.002);
}

TEST(RigConfig, AMotorWithoutAnIdHasTheRobotFilesId) {
  auto c = parseRigYaml(
      "bus: {port: /x}\nmotors: [{name: M1}, {name: M2}, {name: M3}, {name: M4, id: 40}]\n"
      "imus: [{name: imu_S1, port: /a}, {name: imu_S2, port: /b}]\n",
      sv2());
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->motors[0].id, sv2().motors[0].id);
  EXPECT_EQ(c->motors[2].id, sv2().motors[2].id);
  EXPECT_EQ(c->motors[3].id, 40);
}

const std::string kBus = "bus: {port: /x}\n";
const std::string kMotors =
    "motors: [{name: M1, id: 1}, {name: M2, id: 2}, {name: M3, id: 3}, {name: M4, id: 4}]\n";
const std::string kImus = "imus: [{name: imu_S1, port: /a}, {name: imu_S2, port: /b}]\n";

/// The whole message of a refused file.
std::string errorOf(const std::string& yaml) {
  auto c = parseRigYaml(yaml, sv2(), "rig.yaml");
  if (c) return "(accepted)";
  return c.error().message;
}

/// The file is refused with `needle` in the message, and every line of the message starts with
/// True when `line` starts with "<file>:<digits>:<digits>: ".
bool located(const std::string& line, const std::string& file) {
  if (line.rfind(file + ":", 0) != 0) return false;
  std::size_t i = file.size() + 1;
  for (int field = 0; field < 2; ++field) {
    const std::size_t start = i;
    while (i < line.size() && line[i] >= '0' && line[i] <= '9') ++i;
    if (i == start || i >= line.size() || line[i] != ':') return false;
    ++i;
  }
  return i < line.size() && line[i] == ' ';
}

/// "rig.yaml:<line>:<col>: ".
void expectError(const std::string& yaml, const std::string& needle) {
  const std::string message = errorOf(yaml);
  ASSERT_NE(message, "(accepted)") << yaml;
  EXPECT_NE(message.find(needle), std::string::npos) << message;
  std::istringstream lines(message);
  for (std::string line; std::getline(lines, line);)
    EXPECT_TRUE(located(line, "rig.yaml")) << "no file:line:col: " << line;
}

TEST(RigConfig, RejectsBadFieldsWithTheirNames) {
  expectError("motors: []\n", "field 'bus': missing");
  expectError("bus: {baud: 1000000}\n" + kMotors + kImus, "field 'bus.port': missing");
  expectError("bus: {port: /x, baud: 10}\n" + kMotors + kImus,
              "rig.yaml:1:23: field 'bus.baud': value 10: expected an integer in 9600..4500000");
  expectError(kBus + "motors: [{name: M1, id: 1}]\n" + kImus, "robot motor 'M2' is not listed");
  expectError(kBus + "motors: [{name: M9, id: 1}]\n" + kImus,
              "field 'motors[0].name': value M9: expected a motor of robot 'sv2' (M1, M2, M3, M4)");
  expectError(kBus +
                  "motors: [{name: M1, id: 1}, {name: M2, id: 1}, {name: M3, id: 3}, "
                  "{name: M4, id: 4}]\n" +
                  kImus,
              "field 'motors[1].id': value 1: expected a bus ID not used by another motor "
              "(motors[0] has ID 1)");
  expectError(kBus +
                  "motors: [{name: M1, id: 1, sign: -1}, {name: M2, id: 2}, "
                  "{name: M3, id: 3}, {name: M4, id: 4}]\n" +
                  kImus,
              "field 'motors[0].sign': unknown key 'sign': expected no sign: the sign between "
              "device current and tendon pull is the robot file's motors[].direction");
  expectError(kBus + kMotors +
                  "imus: [{name: imu_S1, port: /a, mount: [1, 1, 0, 0]}, "
                  "{name: imu_S2, port: /b}]\n",
              "field 'imus[0].mount': value [1, 1, 0, 0]: expected a unit quaternion");
  expectError(kBus + kMotors + kImus + "loop: {rate: 5000 Hz}\n",
              "field 'loop.rate': value 5000 Hz: expected a frequency in 1 Hz .. 1000 Hz");
  expectError(kBus + kMotors + kImus + "safety: {max_sensr_age: 1 s}\n",
              "field 'safety.max_sensr_age': unknown key 'max_sensr_age': expected one of");
  expectError(kBus + kMotors + kImus + "safety: {max_sensr_age: 1 s}\n",
              "(did you mean 'max_sensor_age'?)");
  expectError("bus: [\n", "rig.yaml:2:1: field '(document)': YAML syntax error");
}

TEST(RigConfig, ADuplicateKeyIsRefusedNotTheFirstOneTaken) {
  // The first value used to win silently: a safety limit of 10 A behind one of 1.5 A.
  expectError(kBus + kMotors + kImus + "safety:\n  max_current: 1.5 A\n  max_current: 10 A\n",
              "rig.yaml:6:3: field 'safety.max_current': duplicate key 'max_current': expected "
              "each key at most once");
  expectError(kBus + kMotors + kImus + "safety:\n  max_current: 10 A\n  max_current: 1.5 A\n",
              "duplicate key 'max_current'");
  expectError("bus: {port: /x, port: /y}\n" + kMotors + kImus, "duplicate key 'port'");
  expectError(kBus + kMotors + kImus + kBus, "field 'bus': duplicate key 'bus'");
}

TEST(RigConfig, IntegersMustBeIntegers) {
  for (const char* id : {"1.0000001", "1e-30", "1.0", "2.5", "0x01", "one", "[1]"}) {
    const std::string yaml = kBus + "motors: [{name: M1, id: " + id +
                             "}, {name: M2, id: 2}, {name: M3, id: 3}, {name: M4, id: 4}]\n" +
                             kImus;
    expectError(yaml, "field 'motors[0].id': value ");
    expectError(yaml, "expected an integer in 0..252");
  }
  expectError(kBus + kMotors + kImus + "safety: {ramp_down_ticks: 2.5}\n",
              "field 'safety.ramp_down_ticks': value 2.5: expected an integer in 1..10000");
  expectError(kBus + kMotors + kImus + "safety: {max_consecutive_bus_errors: -1}\n",
              "value -1: expected an integer in 0..1000");
  expectError(kBus + kMotors + kImus + "loop: {sched_fifo_priority: 50.5}\n",
              "field 'loop.sched_fifo_priority': value 50.5: expected an integer in 0..99");
  expectError("bus: {port: /x, baud: 4e6}\n" + kMotors + kImus,
              "field 'bus.baud': value 4e6: expected an integer in 9600..4500000");
  expectError("bus: {port: /x, current_limit_lsb: 700}\n" + kMotors + kImus,
              "field 'bus.current_limit_lsb': value 700: expected an integer in 1..648");
}

TEST(RigConfig, IdsAreInRange) {
  for (const char* id : {"253", "-1", "300"}) {
    expectError(
        kBus + "motors: [{name: M1, id: " + id +
            "}, {name: M2, id: 2}, {name: M3, id: 3}, {name: M4, id: 4}]\n" + kImus,
        std::string("field 'motors[0].id': value ") + id + ": expected an integer in 0..252");
  }
  auto c = parseRigYaml(kBus +
                            "motors: [{name: M1, id: 0}, {name: M2, id: 252}, {name: M3, id: 3}, "
                            "{name: M4, id: 4}]\n" +
                            kImus,
                        sv2());
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->motors[1].id, 252);
}

TEST(RigConfig, EveryPhysicalQuantityHasItsUnitAndRange) {
  const std::string head = kBus + kMotors + kImus;
  // A bare number is refused, with the unit it needs.
  expectError(head + "safety: {max_current: 1.5}\n",
              "field 'safety.max_current': value 1.5: expected a current in 0 A .. 10 A (bare "
              "number: a unit is required, e.g. '1.5 A')");
  expectError(head + "safety: {max_sensor_age: 0.05}\n",
              "value 0.05: expected a time in 1 ms .. 10 s (bare number");
  expectError(head + "loop: {rate: 100}\n", "value 100: expected a frequency in 1 Hz .. 1000 Hz");
  expectError("bus: {port: /x, reply_timeout: 3}\n" + kMotors + kImus,
              "field 'bus.reply_timeout': value 3: expected a time in 0.1 ms .. 100 ms");
  expectError(head + "imu_reply_timeout: 10\n",
              "field 'imu_reply_timeout': value 10: expected a time in 1 ms .. 1 s");
  expectError(head + "safety: {bending_margin: 0.1}\n", "expected an angle in 0 rad .. 3 rad");
  expectError(head + "safety: {elongation_margin: 0.005}\n", "expected a length in 0 m .. 1 m");
  // A wrong dimension.
  expectError(head + "safety: {max_current: 1.5 s}\n",
              "value 1.5 s: expected a current in 0 A .. 10 A (got a time)");
  // Out of range, in any unit.
  expectError(head + "safety: {max_current: 10.5 A}\n", "value 10.5 A: expected a current in");
  expectError(head + "safety: {max_current: -1 A}\n", "value -1 A: expected a current in");
  expectError(head + "safety: {max_current: 20000 mA}\n", "value 20000 mA: expected a current");
  expectError(head + "safety: {max_sensor_age: 0.5 ms}\n", "value 0.5 ms: expected a time");
  expectError(head + "safety: {max_sensor_age: .nan s}\n", "value .nan s: expected a time");
  expectError(head + "loop: {rate: 2 kHz}\n", "value 2 kHz: expected a frequency");
  expectError("bus: {port: /x, return_delay_time: 3 us}\n" + kMotors + kImus,
              "field 'bus.return_delay_time': value 3 us: expected a time in 0 us .. 508 us in "
              "steps of 2 us");
  expectError("bus: {port: /x, return_delay_time: 1 ms}\n" + kMotors + kImus,
              "value 1 ms: expected a time in 0 us .. 508 us");
}

TEST(RigConfig, KeysOfTheFormatWithoutUnitsNameTheirReplacement) {
  const std::string head = kBus + kMotors + kImus;
  expectError("bus: {port: /x, reply_timeout_ms: 3}\n" + kMotors + kImus,
              "field 'bus.reply_timeout_ms': unknown key 'reply_timeout_ms': expected "
              "'reply_timeout' with a unit, e.g. 'reply_timeout: 3 ms'");
  expectError(head + "imu_reply_timeout_ms: 10\n", "'imu_reply_timeout: 10 ms'");
  expectError(head + "safety: {workspace_margin_rad: 0.1}\n", "'bending_margin: 0.1 rad'");
  expectError(head + "safety: {workspace_margin_m: 0.005}\n", "'elongation_margin: 5 mm'");
  expectError("bus: {port: /x, current_limit: 648}\n" + kMotors + kImus,
              "'current_limit_lsb: 648'");
}

TEST(RigConfig, ANullOrMisshapenEntryIsReportedAtItsLine) {
  expectError(
      kBus + "motors:\n  - {name: M1, id: 1}\n  - null\n  - {name: M3}\n  - {name: M4}\n" + kImus,
      "rig.yaml:4:5: field 'motors[1]': value (empty): expected a map with keys name, id");
  expectError(
      kBus + "motors:\n  - {name: M1, id: 1}\n  -\n  - {name: M3}\n  - {name: M4}\n" + kImus,
      "field 'motors[1]': value (empty): expected a map with keys name, id");
  expectError(
      kBus + "motors:\n  - {name: M1, id: }\n  - {name: M2}\n  - {name: M3}\n  - {name: M4}\n" +
          kImus,
      "rig.yaml:3:16: field 'motors[0].id': empty value: expected an integer in 0..252");
  expectError(kBus + kMotors + "imus: [{name: imu_S1, port: /a}, 7]\n",
              "field 'imus[1]': value 7: expected a map with keys name, port, mount");
  expectError(kBus + "motors: {M1: 1}\n" + kImus, "field 'motors': value {M1: 1}: expected a list");
  expectError("", "rig.yaml:1:1: field '(document)': value (empty): expected a map with keys bus");
}

TEST(RigConfig, EveryProblemOfTheFileIsReported) {
  const std::string message = errorOf("bus: {port: /x, baud: 1.5}\n" + kMotors + kImus +
                                      "safety: {max_current: 3, ramp_down_ticks: 0}\n");
  EXPECT_NE(message.find("bus.baud"), std::string::npos) << message;
  EXPECT_NE(message.find("safety.max_current"), std::string::npos) << message;
  EXPECT_NE(message.find("safety.ramp_down_ticks"), std::string::npos) << message;
}

TEST(RigConfig, TheExampleFileParses) {
  auto c = loadRigFile("config/rig.example.yaml", sv2());
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->bus_baud, 4'000'000u);
  EXPECT_EQ(c->motors.size(), 4u);
  EXPECT_EQ(c->imus.size(), 2u);
  EXPECT_EQ(c->safety.ramp_down_ticks, 10u);
  EXPECT_DOUBLE_EQ(c->safety.max_current_a, 1.5);
  EXPECT_DOUBLE_EQ(c->safety.max_sensor_age_s, 0.05);
  EXPECT_DOUBLE_EQ(c->reply_timeout_ms, 3.0);
  EXPECT_DOUBLE_EQ(c->rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(c->safety.workspace_margin_m, 0.005);
  auto missing = loadRigFile("config/no_such_rig.yaml", sv2());
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message,
            "config/no_such_rig.yaml: cannot read the rig file: No such file or directory");
}

}  // namespace
}  // namespace softshape::rig
