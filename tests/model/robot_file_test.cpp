// Robot file format: unit parser, built-in robots, every rejection case, mutation robustness.

#include "softshape/model/robot_file.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace softshape {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kPi = std::numbers::pi;

std::filesystem::path sourceRoot() {
  // CTest sets SOFTSHAPE_DATA_DIR to the repository root; otherwise derive it from this file's
  // path (tests/model/robot_file_test.cpp), which is relative when ccache rewrites paths.
  if (const char* dir = std::getenv("SOFTSHAPE_DATA_DIR"); dir != nullptr && *dir != '\0')
    return std::filesystem::path(dir);
  return std::filesystem::absolute(
      std::filesystem::path(__FILE__).parent_path().parent_path().parent_path());
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ------------------------------------------------------------------------------------------------
// Units

struct Conversion {
  const char* text;
  double si;
  Dimension dimension;
};

TEST(RobotFileUnits, ConvertsToSi) {
  const std::vector<Conversion> cases{
      {"95 mm", 0.095, dims::kLength},
      {"0.095 m", 0.095, dims::kLength},
      {"95mm", 0.095, dims::kLength},
      {"1 cm", 0.01, dims::kLength},
      {"5 um", 5e-6, dims::kLength},
      {"5 \xC2\xB5m", 5e-6, dims::kLength},
      {"5 \xCE\xBCm", 5e-6, dims::kLength},
      {"1e3 mm", 1.0, dims::kLength},
      {"-15 mm", -0.015, dims::kLength},
      {"+2 km", 2000.0, dims::kLength},
      {"0.543 kg", 0.543, dims::kMass},
      {"3 g", 0.003, dims::kMass},
      {"0.854 s", 0.854, dims::kTime},
      {"20 ms", 0.02, dims::kTime},
      {"0.367 MPa", 3.67e5, dims::kPressure},
      {"201 kPa", 2.01e5, dims::kPressure},
      {"1 GPa", 1e9, dims::kPressure},
      {"12 Pa", 12.0, dims::kPressure},
      {"0.5 N", 0.5, dims::kForce},
      {"2 N*m", 2.0, dims::kTorque},
      {"2 N\xC2\xB7m", 2.0, dims::kTorque},
      {"2.6 N*m/A", 2.6, dims::kTorqueConstant},
      {"1.3 A", 1.3, dims::kCurrent},
      {"2.69 mA", 2.69e-3, dims::kCurrent},
      {"1.2 rad", 1.2, dims::kAngle},
      {"90 deg", kPi / 2.0, dims::kAngle},
      {"32 rpm", 32.0 * 2.0 * kPi / 60.0, dims::kAngularVelocity},
      {"3 rad/s", 3.0, dims::kAngularVelocity},
      {"9.81 m/s^2", 9.81, dims::kAcceleration},
      {"5.3e-5 kg*m^2", 5.3e-5, dims::kInertia},
      {"1 g*mm^2", 1e-9, dims::kInertia},
      {"0.1 N*m*s/rad", 0.1, dims::kRotationalDamping},
      {"400 N*s/m", 400.0, dims::kLinearDamping},
      {"3.4 N*m/rad", 3.4, dims::kRotationalStiffness},
      {"12.8 kN/m", 12800.0, dims::kLinearStiffness},
      {"2 N/mm", 2000.0, dims::kLinearStiffness},
      {"1 min", 60.0, dims::kTime},
      {"0.3", 0.3, dims::kDimensionless},
  };
  for (const auto& c : cases) {
    const auto q = parseQuantity(c.text);
    ASSERT_TRUE(q.hasValue()) << c.text << ": " << q.error().message;
    EXPECT_NEAR(q->value, c.si, 1e-12 * std::max(1.0, std::abs(c.si))) << c.text;
    EXPECT_TRUE(q->dimension == c.dimension) << c.text << " gave " << siUnit(q->dimension);
    const auto as = parseQuantityAs(c.text, c.dimension);
    ASSERT_TRUE(as.hasValue()) << c.text;
    EXPECT_EQ(*as, q->value);
  }
}

TEST(RobotFileUnits, RejectsMalformedValues) {
  const std::vector<std::pair<const char*, const char*>> cases{
      {"", "empty value"},
      {"mm", "not a number"},
      {"--1 m", "not a number"},
      {"95 mmm", "unknown unit 'mmm'"},
      {"95 kdeg", "unknown unit 'kdeg'"},
      {"95 m/s/s", "at most one '/'"},
      {"95 m^x", "bad exponent"},
      {"95 m^0", "bad exponent"},
      {"95 m s", "no spaces"},
      {"95 m**s", "malformed unit"},
      {"nan m", "not a finite number"},
      {"inf m", "not a finite number"},
      {"1e400 m", "out of range"},
      {"1e300 GPa^9", "out of range"},
  };
  for (const auto& [text, reason] : cases) {
    const auto q = parseQuantity(text);
    ASSERT_FALSE(q.hasValue()) << text;
    EXPECT_THAT(q.error().message, HasSubstr(reason)) << text;
  }
}

TEST(RobotFileUnits, RejectsWrongDimensionAndBareNumbers) {
  auto bare = parseQuantityAs("0.095", dims::kLength);
  ASSERT_FALSE(bare.hasValue());
  EXPECT_EQ(bare.error().message, "bare number: a unit is required, e.g. '0.095 m'");
  auto wrong = parseQuantityAs("3 kg", dims::kLength);
  ASSERT_FALSE(wrong.hasValue());
  EXPECT_EQ(wrong.error().message, "got a mass");
  // N*m (torque) is not N*m/rad (stiffness): the radian is a base dimension here.
  auto torque = parseQuantityAs("3 N*m", dims::kRotationalStiffness);
  ASSERT_FALSE(torque.hasValue());
  EXPECT_EQ(torque.error().message, "got a torque");
  auto odd = parseQuantityAs("3 m/s", dims::kAcceleration);
  ASSERT_FALSE(odd.hasValue());
  EXPECT_EQ(odd.error().message, "got a quantity in m*s^-1");
  EXPECT_EQ(siUnit(dims::kRotationalDamping), "N*m*s/rad");
  EXPECT_EQ(dimensionNoun(dims::kPressure), "a pressure");
}

// ------------------------------------------------------------------------------------------------
// Built-in robots

TEST(RobotFileBuiltins, ListsAndEmbedsTheFilesUnderRobots) {
  EXPECT_EQ(listBuiltinRobots(), (std::vector<std::string>{"sv1", "sv1_rig", "sv2"}));
  for (const auto& name : listBuiltinRobots()) {
    const auto text = builtinRobotYaml(name);
    ASSERT_TRUE(text.has_value()) << name;
    EXPECT_EQ(std::string(*text), readText(sourceRoot() / "robots" / (name + ".yaml"))) << name;
  }
  EXPECT_FALSE(builtinRobotYaml("sv3").has_value());
}

double bendingStiffness(const SegmentDescription& s) {
  return s.youngs_modulus * kPi * std::pow(s.radius, 4) / (4.0 * s.rest_length);
}
double axialStiffness(const SegmentDescription& s) {
  return s.youngs_modulus * kPi * s.radius * s.radius / s.rest_length;
}

void expectS1(const RobotDescription& r) {
  const auto& s = r.segments.at(0);
  EXPECT_EQ(s.name, "S1");
  EXPECT_DOUBLE_EQ(s.rest_length, 0.095);
  EXPECT_DOUBLE_EQ(s.radius, 0.0325);
  EXPECT_DOUBLE_EQ(s.youngs_modulus, 3.67e5);
  EXPECT_DOUBLE_EQ(s.poisson_ratio, 0.3);
  ASSERT_TRUE(s.damping_eta.has_value());
  EXPECT_DOUBLE_EQ(*s.damping_eta, 0.854);
  EXPECT_FALSE(s.damping_diagonal.has_value());
  EXPECT_FALSE(s.stiffness_diagonal.has_value());
  EXPECT_TRUE(s.actuated);
  EXPECT_EQ(s.frozen, (std::array<bool, 3>{false, false, false}));
  // docs/model.md §4: S1 K = diag(3.385, 3.385, 1.282e4).
  EXPECT_NEAR(bendingStiffness(s), 3.385, 5e-4);
  EXPECT_NEAR(axialStiffness(s), 1.282e4, 1.0);
  // Mass split: silicone = ρ_DS30 π r² L0, the platform carries the rest of Table II's 0.543 kg.
  const double silicone = 1080.0 * kPi * s.radius * s.radius * s.rest_length;
  EXPECT_NEAR(s.mass, silicone, 1e-3);
  const auto& platform = r.rigid_bodies.at(0);
  EXPECT_EQ(platform.name, "platform_S1");
  EXPECT_EQ(platform.segment, 0);
  EXPECT_NEAR(s.mass + platform.mass, 0.543, 1e-12);
  const double disc = platform.mass * s.radius * s.radius;
  EXPECT_NEAR(platform.inertia(0, 0), disc / 4.0, 1e-3 * disc);
  EXPECT_NEAR(platform.inertia(1, 1), disc / 4.0, 1e-3 * disc);
  EXPECT_NEAR(platform.inertia(2, 2), disc / 2.0, 1e-3 * disc);
  EXPECT_EQ(platform.inertia(0, 1), 0.0);
  const auto& imu_body = r.rigid_bodies.at(1);
  EXPECT_EQ(imu_body.segment, 0);
  EXPECT_DOUBLE_EQ(imu_body.mass, 0.003);

  ASSERT_EQ(r.tendons.size(), 4U);
  ASSERT_EQ(r.motors.size(), 4U);
  const double d = 0.02;
  const std::array<Eigen::Vector2d, 4> offsets{Eigen::Vector2d(d, d),
                                               Eigen::Vector2d(d, -d),
                                               Eigen::Vector2d(-d, d),
                                               Eigen::Vector2d(-d, -d)};
  for (std::size_t j = 0; j < 4; ++j) {
    const auto& t = r.tendons[j];
    EXPECT_EQ(t.segment, 0);
    EXPECT_EQ(t.motor, static_cast<int>(j));
    EXPECT_NEAR((t.offset - offsets[j]).norm(), 0.0, 1e-15) << j;
    EXPECT_DOUBLE_EQ(t.min_tension, 0.5);
    const auto& m = r.motors[j];
    EXPECT_EQ(m.id, static_cast<int>(j) + 1);
    EXPECT_DOUBLE_EQ(m.spool_radius, 0.010);
    EXPECT_DOUBLE_EQ(m.torque_constant, 2.6);
    EXPECT_DOUBLE_EQ(m.current_unit, 2.69e-3);
    EXPECT_EQ(m.current_limit, 648);
    EXPECT_NEAR(m.speed_limit, 30.0 * 2.0 * kPi / 60.0, 1e-12);
    EXPECT_DOUBLE_EQ(m.stall_torque, 3.4);
    EXPECT_EQ(m.direction, 1);
  }
  EXPECT_NEAR((r.gravity - Vector3(0, 0, -9.81)).norm(), 0.0, 1e-15);
  EXPECT_TRUE(r.base.isometry().isApprox(Isometry3::Identity()));
  EXPECT_DOUBLE_EQ(r.limits.max_bending, 1.2);
  EXPECT_DOUBLE_EQ(r.limits.min_elongation, -0.015);
  EXPECT_DOUBLE_EQ(r.limits.max_elongation, 0.005);
  EXPECT_EQ(r.quadrature_points, 8);
}

TEST(RobotFileBuiltins, Sv1IsS1AloneWithTableIIValues) {
  const auto r = loadRobot("sv1");
  ASSERT_TRUE(r.hasValue()) << r.error().message;
  EXPECT_EQ(r->name, "sv1");
  EXPECT_EQ(r->source, "robots/sv1.yaml");
  ASSERT_EQ(r->segments.size(), 1U);
  expectS1(*r);
  EXPECT_EQ(r->rigid_bodies.size(), 2U);
  ASSERT_EQ(r->imus.size(), 1U);
  EXPECT_EQ(r->imus[0].segment, 0);
  EXPECT_TRUE(r->imus[0].mount.isApprox(Quaternion::Identity()));
}

TEST(RobotFileBuiltins, Sv2AddsPassiveS2WithFrozenElongation) {
  const auto r = loadRobot("sv2");
  ASSERT_TRUE(r.hasValue()) << r.error().message;
  EXPECT_EQ(r->name, "sv2");
  ASSERT_EQ(r->segments.size(), 2U);
  expectS1(*r);
  const auto& s2 = r->segments[1];
  EXPECT_EQ(s2.name, "S2");
  EXPECT_DOUBLE_EQ(s2.rest_length, 0.3);
  EXPECT_DOUBLE_EQ(s2.radius, 0.0325);
  EXPECT_DOUBLE_EQ(s2.mass, 0.639);
  EXPECT_DOUBLE_EQ(s2.youngs_modulus, 2.01e5);
  ASSERT_TRUE(s2.damping_eta.has_value());
  EXPECT_DOUBLE_EQ(*s2.damping_eta, 0.191);
  EXPECT_FALSE(s2.actuated);
  EXPECT_EQ(s2.frozen, (std::array<bool, 3>{false, false, true}));
  EXPECT_TRUE(s2.mount.isometry().isApprox(Isometry3::Identity()));
  // docs/model.md §4: S2 K = diag(0.587, 0.587, 2.223e3).
  EXPECT_NEAR(bendingStiffness(s2), 0.587, 5e-4);
  EXPECT_NEAR(axialStiffness(s2), 2.223e3, 1.0);
  ASSERT_EQ(r->rigid_bodies.size(), 3U);
  EXPECT_EQ(r->rigid_bodies[2].segment, 1);
  EXPECT_DOUBLE_EQ(r->rigid_bodies[2].mass, 0.003);
  ASSERT_EQ(r->imus.size(), 2U);
  EXPECT_EQ(r->imus[0].segment, 0);
  EXPECT_EQ(r->imus[1].segment, 1);
  for (const auto& t : r->tendons) EXPECT_EQ(t.segment, 0);
}

TEST(RobotFileBuiltins, LoadsAFileByPathAndReportsUnknownNames) {
  const std::string path = (sourceRoot() / "robots" / "sv2.yaml").string();
  const auto by_path = loadRobot(path);
  ASSERT_TRUE(by_path.hasValue()) << by_path.error().message;
  EXPECT_EQ(by_path->source, path);
  EXPECT_EQ(by_path->segments.size(), 2U);

  const auto unknown = loadRobot("sv9");
  ASSERT_FALSE(unknown.hasValue());
  EXPECT_EQ(unknown.error().message,
            "robot 'sv9': not a built-in robot (sv1, sv1_rig, sv2) and not a readable file");
  const auto missing = parseRobotFile("/nonexistent/robot.yaml");
  ASSERT_FALSE(missing.hasValue());
  EXPECT_EQ(missing.error().message,
            "/nonexistent/robot.yaml: cannot read the robot file: No such file or directory");
}

// ------------------------------------------------------------------------------------------------
// A small valid robot exercising every feature; the rejection cases edit it.

const std::string kValid = R"(name: test_robot
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
segments:
  - name: A
    rest_length: 95 mm
    radius: 32.5 mm
    mass: 0.34 kg
    youngs_modulus: 0.367 MPa
    poisson_ratio: 0.3
    damping: {eta: 0.854 s}
    actuated: true
  - name: B
    rest_length: 0.3 m
    radius: 0.0325 m
    mass: 639 g
    youngs_modulus: 201 kPa
    poisson_ratio: 0.45
    damping:
      diagonal: [0.1 N*m*s/rad, 0.2 N*m*s/rad, 400 N*s/m]
    stiffness: [0.6 N*m/rad, 0.7 N*m/rad, 2000 N/m]
    frozen: [dL]
    actuated: false
    mount:
      translation: [0 m, 0 m, 5 mm]
      rotation: {axis: [0, 0, 2], angle: 90 deg}
rigid_bodies:
  - name: platform
    segment: 0
    mass: 0.2 kg
    com: [0 m, 0 m, 1 mm]
    inertia: [5e-5 kg*m^2, 5e-5 kg*m^2, 1e-4 kg*m^2]
tendons:
  - name: T1
    segment: A
    offset: [20 mm, 0 mm]
    min_tension: 0.5 N
    motor: 0
  - name: T2
    segment: 0
    offset: [-20 mm, 0 mm]
    min_tension: 0.25 N
    motor: M2
motors:
  - name: M1
    id: 1
    spool_radius: 10 mm
    torque_constant: 2.6 N*m/A
    current_unit: 2.69 mA
    current_limit: 648
    speed_limit: 32 rpm
    direction: 1
  - name: M2
    id: 2
    spool_radius: 1 cm
    torque_constant: 2.6 N*m/A
    current_unit: 2.69 mA
    current_limit: 600
    speed_limit: 3 rad/s
    direction: -1
imus:
  - name: imu_A
    segment: A
    mount: [1, 0, 0, 0]
workspace:
  max_bending: 1.2 rad
  min_elongation: -15 mm
  max_elongation: 5 mm
quadrature_points: 8
)";

constexpr const char* kSource = "test.yaml";

TEST(RobotFileParse, ValidFileGivesSiValues) {
  const auto r = parseRobotYaml(kValid, kSource);
  ASSERT_TRUE(r.hasValue()) << r.error().message;
  EXPECT_EQ(r->name, "test_robot");
  EXPECT_EQ(r->source, kSource);
  ASSERT_EQ(r->segments.size(), 2U);
  const auto& b = r->segments[1];
  EXPECT_DOUBLE_EQ(b.mass, 0.639);
  EXPECT_DOUBLE_EQ(b.youngs_modulus, 2.01e5);
  EXPECT_DOUBLE_EQ(b.poisson_ratio, 0.45);
  EXPECT_FALSE(b.damping_eta.has_value());
  ASSERT_TRUE(b.damping_diagonal.has_value());
  EXPECT_EQ(*b.damping_diagonal, Vector3(0.1, 0.2, 400.0));
  ASSERT_TRUE(b.stiffness_diagonal.has_value());
  EXPECT_EQ(*b.stiffness_diagonal, Vector3(0.6, 0.7, 2000.0));
  EXPECT_EQ(b.frozen, (std::array<bool, 3>{false, false, true}));
  EXPECT_NEAR((b.mount.translation - Vector3(0, 0, 0.005)).norm(), 0.0, 1e-15);
  // Axis [0, 0, 2] is normalised; 90° about z maps x to y.
  EXPECT_NEAR(
      (b.mount.isometry().linear() * Vector3::UnitX() - Vector3::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_EQ(r->rigid_bodies[0].segment, 0);
  EXPECT_NEAR((r->rigid_bodies[0].com - Vector3(0, 0, 0.001)).norm(), 0.0, 1e-15);
  EXPECT_EQ(r->tendons[0].segment, 0);  // by name
  EXPECT_EQ(r->tendons[1].motor, 1);    // by name
  EXPECT_DOUBLE_EQ(r->tendons[1].min_tension, 0.25);
  EXPECT_DOUBLE_EQ(r->motors[1].spool_radius, 0.01);
  EXPECT_EQ(r->motors[1].current_limit, 600);
  EXPECT_EQ(r->motors[1].direction, -1);
  EXPECT_EQ(r->imus[0].segment, 0);
}

TEST(RobotFileParse, OptionalFieldsTakeDocumentedDefaults) {
  const std::string minimal = R"(name: bare
gravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]
segments:
  - rest_length: 0.1 m
    radius: 0.01 m
    mass: 0.1 kg
    youngs_modulus: 1 MPa
    poisson_ratio: 0.5
    damping: {eta: 0 s}
    actuated: false
workspace: {max_bending: 90 deg, min_elongation: 0 m, max_elongation: 0 m}
)";
  const auto r = parseRobotYaml(minimal, kSource);
  ASSERT_TRUE(r.hasValue()) << r.error().message;
  EXPECT_EQ(r->segments[0].name, "S1");
  EXPECT_EQ(r->quadrature_points, 8);
  EXPECT_TRUE(r->tendons.empty());
  EXPECT_TRUE(r->motors.empty());
  EXPECT_DOUBLE_EQ(r->limits.max_bending, kPi / 2.0);
  EXPECT_DOUBLE_EQ(*r->segments[0].damping_eta, 0.0);
}

TEST(RobotFileParse, FrozenElongationIsAllowedOnAnActuatedSegment) {
  std::string text = kValid;
  const std::string anchor = "    damping: {eta: 0.854 s}\n";
  text.replace(text.find(anchor), anchor.size(), anchor + "    frozen: [dL]\n");
  const auto r = parseRobotYaml(text, kSource);
  ASSERT_TRUE(r.hasValue()) << r.error().message;
  EXPECT_EQ(r->segments[0].frozen, (std::array<bool, 3>{false, false, true}));
}

// ------------------------------------------------------------------------------------------------
// Rejections: each case edits kValid, then the message must name the file, the line and column
// of the offending node (computed here from the edited text), the field, the value and the
// expectation.

struct Rejection {
  const char* label;
  std::string context;      // unique text in kValid to replace
  std::string replacement;  // what it becomes
  std::string locate;       // unique text in the edited file whose first character is reported
  std::string field;
  std::string what;         // "value ..." / "missing" / "unknown key '...'"
  std::string expectation;  // a prefix of the expectation
};

void PrintTo(const Rejection& r, std::ostream* os) {
  *os << r.label;
}

std::string replaceOnce(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos || text.find(from, at + 1) != std::string::npos) {
    ADD_FAILURE() << "test bug: '" << from << "' is not unique in the valid text";
    return text;
  }
  std::string out = text;
  out.replace(at, from.size(), to);
  return out;
}

/// "<line>:<col>" (1-based) of `needle` in `text`; a '|' in the needle marks the reported
/// character (default: the needle's first character). The needle must occur exactly once.
std::string lineColumn(const std::string& text, const std::string& needle) {
  std::string plain = needle;
  std::size_t offset = 0;
  if (const auto bar = needle.find('|'); bar != std::string::npos) {
    plain.erase(bar, 1);
    offset = bar;
  }
  const auto found = text.find(plain);
  if (found == std::string::npos || text.find(plain, found + 1) != std::string::npos) {
    ADD_FAILURE() << "test bug: '" << needle << "' is not unique in the edited text";
    return "?:?";
  }
  const auto at = found + offset;
  const auto line_start = text.rfind('\n', at);
  const std::size_t column = line_start == std::string::npos ? at + 1 : at - line_start;
  const auto line =
      1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  return fmt::format("{}:{}", line, column);
}

class RobotFileRejects : public ::testing::TestWithParam<Rejection> {};

TEST_P(RobotFileRejects, WithFileLineFieldValueAndExpectation) {
  const Rejection& c = GetParam();
  const std::string text = replaceOnce(kValid, c.context, c.replacement);
  std::optional<Expected<RobotDescription>> r;
  ASSERT_NO_THROW(r.emplace(parseRobotYaml(text, kSource)));
  ASSERT_FALSE(r->hasValue()) << c.label << ": accepted\n" << text;
  const std::string expected = fmt::format("{}:{}: field '{}': {}: expected {}",
                                           kSource,
                                           lineColumn(text, c.locate),
                                           c.field,
                                           c.what,
                                           c.expectation);
  EXPECT_THAT(r->error().message, HasSubstr(expected)) << c.label;
}

// clang-format off
const std::vector<Rejection> kRejections{
  {"negative radius", "radius: 0.0325 m", "radius: -0.03 m", "-0.03 m",
   "segments[1].radius", "value -0.03 m", "a length in 0.0001..1 m (plausible range, docs/model.md §8)"},
  {"zero rest length", "rest_length: 95 mm", "rest_length: 0 mm", "rest_length: |0 mm",
   "segments[0].rest_length", "value 0 mm", "a length in 0.001..10 m (plausible range, docs/model.md §8)"},
  {"zero segment mass", "mass: 0.34 kg", "mass: 0 kg", "0 kg",
   "segments[0].mass", "value 0 kg", "a mass > 0 kg"},
  {"negative modulus", "youngs_modulus: 201 kPa", "youngs_modulus: -201 kPa", "-201 kPa",
   "segments[1].youngs_modulus", "value -201 kPa", "a pressure in 100..1e+12 Pa (plausible range, docs/model.md §8)"},
  {"negative rigid-body mass", "mass: 0.2 kg", "mass: -0.2 kg", "-0.2 kg",
   "rigid_bodies[0].mass", "value -0.2 kg", "a mass > 0 kg"},
  {"negative spool radius", "spool_radius: 1 cm", "spool_radius: -1 cm", "-1 cm",
   "motors[1].spool_radius", "value -1 cm", "a length > 0 m"},
  {"NaN", "radius: 32.5 mm", "radius: nan mm", "nan mm",
   "segments[0].radius", "value nan mm", "a length in 0.0001..1 m (not a finite number)"},
  {"YAML NaN", "radius: 32.5 mm", "radius: .nan", ".nan",
   "segments[0].radius", "value .nan", "a length in 0.0001..1 m (not a number)"},
  {"infinity", "rest_length: 0.3 m", "rest_length: inf m", "inf m",
   "segments[1].rest_length", "value inf m", "a length in 0.001..10 m (not a finite number)"},
  {"bare number", "rest_length: 95 mm", "rest_length: 0.095", "0.095\n",
   "segments[0].rest_length", "value 0.095",
   "a length in 0.001..10 m (bare number: a unit is required, e.g. '0.095 m')"},
  {"wrong dimension", "radius: 32.5 mm", "radius: 32.5 kg", "32.5 kg",
   "segments[0].radius", "value 32.5 kg", "a length in 0.0001..1 m (got a mass)"},
  {"wrong unit for a modulus", "youngs_modulus: 0.367 MPa", "youngs_modulus: 0.367 N", "0.367 N",
   "segments[0].youngs_modulus", "value 0.367 N", "a pressure in 100..1e+12 Pa (got a force)"},
  {"unknown unit", "radius: 32.5 mm", "radius: 32.5 mmm", "32.5 mmm",
   "segments[0].radius", "value 32.5 mmm", "a length in 0.0001..1 m (unknown unit 'mmm')"},
  {"wrong gravity unit", "-9.81 m/s^2", "-9.81 m/s", "-9.81 m/s",
   "gravity[2]", "value -9.81 m/s", "an acceleration [m/s^2] (got a quantity in m*s^-1)"},
  {"unknown key (typo)", "    radius: 32.5 mm", "    radus: 32.5 mm", "radus",
   "segments[0].radus", "unknown key 'radus'", "one of name, rest_length, radius"},
  {"unknown key suggestion", "    radius: 32.5 mm", "    radus: 32.5 mm", "radus",
   "segments[0].radus", "unknown key 'radus'", "one of name, rest_length, radius, mass, "
   "youngs_modulus, poisson_ratio, damping, stiffness, frozen, actuated, mount (did you mean 'radius'?)"},
  {"unknown top-level key", "quadrature_points: 8", "quadrature_point: 8", "quadrature_point",
   "quadrature_point", "unknown key 'quadrature_point'", "one of name"},
  {"missing field", "    radius: 32.5 mm\n", "", "name: A",
   "segments[0].radius", "missing", "a length in 0.0001..1 m"},
  {"missing poisson ratio", "    poisson_ratio: 0.45\n", "", "name: B",
   "segments[1].poisson_ratio", "missing", "a dimensionless number in (-1, 0.5]"},
  {"missing workspace", "workspace:\n  max_bending: 1.2 rad\n  min_elongation: -15 mm\n"
   "  max_elongation: 5 mm\n", "", "name: test_robot",
   "workspace", "missing", "a map with keys max_bending"},
  {"empty value", "mass: 0.34 kg", "mass:", "|mass:\n    youngs_modulus: 0.367",
   "segments[0].mass", "empty value", "a mass > 0 kg"},
  {"duplicate key", "    mass: 0.34 kg\n", "    mass: 0.34 kg\n    mass: 0.35 kg\n", "mass: 0.35 kg",
   "segments[0].mass", "duplicate key 'mass'", "each key at most once"},
  {"damping both ways", "damping: {eta: 0.854 s}",
   "damping: {eta: 0.854 s, diagonal: [1 N*m*s/rad, 1 N*m*s/rad, 1 N*s/m]}", "{eta: 0.854 s,",
   "segments[0].damping", "value {eta: 0.854 s, diagonal: [1 N*m*s/rad, 1 N*m*s/rad, 1 N*s/m]}",
   "a map with exactly one of eta (a time in 0..100 s, D = eta K) or diagonal (a list [N*m*s/rad, "
   "N*m*s/rad, N*s/m]) (damping given both ways)"},
  {"damping not given", "damping: {eta: 0.854 s}", "damping: {}", "{}",
   "segments[0].damping", "value {}", "a map with exactly one of eta"},
  {"damping missing", "    damping: {eta: 0.854 s}\n", "", "name: A",
   "segments[0].damping", "missing", "a map with exactly one of eta"},
  {"unit-less damping", "damping: {eta: 0.854 s}", "damping: 0.854", "0.854\n",
   "segments[0].damping", "value 0.854", "a map with exactly one of eta"},
  {"unit-less eta", "damping: {eta: 0.854 s}", "damping: {eta: 0.854}", "0.854}",
   "segments[0].damping.eta", "value 0.854", "a time in 0..100 s (bare number"},
  {"eta with a wrong unit", "damping: {eta: 0.854 s}", "damping: {eta: 0.854 N*s/m}", "0.854 N*s/m",
   "segments[0].damping.eta", "value 0.854 N*s/m", "a time in 0..100 s (got a linear damping)"},
  {"diagonal with a wrong unit", "400 N*s/m", "400 N*m*s/rad", "400 N*m*s/rad",
   "segments[1].damping.diagonal[2]", "value 400 N*m*s/rad",
   "a linear damping >= 0 N*s/m (got a rotational damping)"},
  {"stiffness wrong size", "stiffness: [0.6 N*m/rad, 0.7 N*m/rad, 2000 N/m]",
   "stiffness: [0.6 N*m/rad, 0.7 N*m/rad]", "[0.6 N*m/rad, 0.7 N*m/rad]",
   "segments[1].stiffness", "value [0.6 N*m/rad, 0.7 N*m/rad]", "a list of 3 stiffnesses"},
  // Finite but absurd physical parameters: outside the plausible ranges of docs/model.md §8.
  {"absurd radius", "radius: 32.5 mm", "radius: 1e200 m", "1e200 m",
   "segments[0].radius", "value 1e200 m", "a length in 0.0001..1 m (plausible range, docs/model.md §8)"},
  {"radius above 1 m", "radius: 0.0325 m", "radius: 1.5 m", "1.5 m",
   "segments[1].radius", "value 1.5 m", "a length in 0.0001..1 m (plausible range, docs/model.md §8)"},
  {"radius below 0.1 mm", "radius: 32.5 mm", "radius: 50 um", "50 um",
   "segments[0].radius", "value 50 um", "a length in 0.0001..1 m (plausible range, docs/model.md §8)"},
  {"rest length above 10 m", "rest_length: 0.3 m", "rest_length: 20 m", "rest_length: |20 m",
   "segments[1].rest_length", "value 20 m", "a length in 0.001..10 m (plausible range, docs/model.md §8)"},
  {"absurd modulus", "youngs_modulus: 201 kPa", "youngs_modulus: 1e15 Pa", "1e15 Pa",
   "segments[1].youngs_modulus", "value 1e15 Pa", "a pressure in 100..1e+12 Pa (plausible range, docs/model.md §8)"},
  {"modulus below 100 Pa", "youngs_modulus: 0.367 MPa", "youngs_modulus: 0.367 Pa", "0.367 Pa",
   "segments[0].youngs_modulus", "value 0.367 Pa", "a pressure in 100..1e+12 Pa (plausible range, docs/model.md §8)"},
  {"absurd density", "mass: 0.34 kg", "mass: 340 kg", "340 kg",
   "segments[0].mass", "value 340 kg",
   "a mass giving a density mass / (pi radius^2 rest_length) in 10..25000 kg/m^3 (got 1.079e+06 "
   "kg/m^3; plausible range"},
  {"density of a gas", "mass: 639 g", "mass: 1 g", "1 g\n",
   "segments[1].mass", "value 1 g",
   "a mass giving a density mass / (pi radius^2 rest_length) in 10..25000 kg/m^3 (got 1.005 "
   "kg/m^3"},
  {"absurd eta", "damping: {eta: 0.854 s}", "damping: {eta: 1e6 s}", "1e6 s",
   "segments[0].damping.eta", "value 1e6 s", "a time in 0..100 s (plausible range, docs/model.md §8)"},
  {"absurd damping diagonal", "400 N*s/m", "1e12 N*s/m", "1e12 N*s/m",
   "segments[1].damping.diagonal[2]", "value 1e12 N*s/m",
   "a linear damping in 0..1e+08 N*s/m (plausible range, docs/model.md §8)"},
  {"absurd stiffness", "2000 N/m", "1e200 N/m", "1e200 N/m",
   "segments[1].stiffness[2]", "value 1e200 N/m", "a linear stiffness in (0, 1e+12] N/m (plausible range, docs/model.md §8)"},
  {"absurd rigid-body mass", "mass: 0.2 kg", "mass: 2000 kg", "2000 kg",
   "rigid_bodies[0].mass", "value 2000 kg", "a mass > 0 kg and <= 1000 kg (plausible range, docs/model.md §8)"},
  {"absurd centre of mass", "com: [0 m, 0 m, 1 mm]", "com: [0 m, 0 m, 1 km]", "[0 m, 0 m, 1 km]",
   "rigid_bodies[0].com", "value [0 m, 0 m, 1 km]", "a centre of mass within 10 m of the tip"},
  {"absurd gravity", "-9.81 m/s^2]", "-981 m/s^2]", "[0 m/s^2, 0 m/s^2, -981 m/s^2]",
   "gravity", "value [0 m/s^2, 0 m/s^2, -981 m/s^2]", "an acceleration of norm <= 100 m/s^2"},
  {"tendon on a passive segment", "name: T2\n    segment: 0", "name: T2\n    segment: 1",
   "1\n    offset: [-20", "tendons[1].segment", "value 1",
   "an actuated segment (segments[1] 'B' has actuated: false)"},
  {"tendon segment out of range", "name: T2\n    segment: 0", "name: T2\n    segment: 5",
   "5\n    offset", "tendons[1].segment", "value 5", "a segment index in 0..1 or a segment name"},
  {"tendon motor out of range", "motor: 0", "motor: 7", "7\n",
   "tendons[0].motor", "value 7", "a motor index in 0..1 or a motor name"},
  {"tendon motor unknown name", "motor: M2", "motor: M9", "M9",
   "tendons[1].motor", "value M9", "a motor index in 0..1 or a motor name"},
  {"two tendons on one motor", "motor: M2", "motor: M1", "M1\nmotors",
   "tendons[1].motor", "value M1", "a motor not driving another tendon (tendons[0] uses motors[0])"},
  {"negative pretension", "min_tension: 0.25 N", "min_tension: -0.25 N", "-0.25 N",
   "tendons[1].min_tension", "value -0.25 N", "a force >= 0 N"},
  {"imu segment out of range", "name: imu_A\n    segment: A", "name: imu_A\n    segment: C", "C\n",
   "imus[0].segment", "value C", "a segment index in 0..1 or a segment name"},
  {"rigid body segment out of range", "name: platform\n    segment: 0",
   "name: platform\n    segment: -1", "-1\n    mass: 0.2 kg", "rigid_bodies[0].segment", "value -1",
   "a segment index in 0..1 or a segment name"},
  {"duplicate motor ID", "id: 2", "id: 1", "1\n    spool_radius: 1 cm",
   "motors[1].id", "value 1", "a bus ID not used by another motor (motors[0] has ID 1)"},
  {"motor ID above 252", "id: 2", "id: 253", "253",
   "motors[1].id", "value 253", "an integer in 0..252"},
  {"motor ID negative", "id: 2", "id: -1", "-1\n    spool_radius: 1 cm",
   "motors[1].id", "value -1", "an integer in 0..252"},
  {"motor ID not an integer", "id: 2", "id: 2.5", "id: |2.5",
   "motors[1].id", "value 2.5", "an integer in 0..252"},
  {"bad direction", "direction: -1", "direction: 2", "2\nimus",
   "motors[1].direction", "value 2", "+1 or -1"},
  {"speed limit wrong unit", "speed_limit: 32 rpm", "speed_limit: 32 rad", "32 rad",
   "motors[0].speed_limit", "value 32 rad", "an angular velocity > 0 rad/s (got an angle)"},
  {"torque constant bare", "torque_constant: 2.6 N*m/A\n    current_unit: 2.69 mA\n    current_limit: 648",
   "torque_constant: 2.6\n    current_unit: 2.69 mA\n    current_limit: 648", "2.6\n",
   "motors[0].torque_constant", "value 2.6", "a torque constant > 0 N*m/A (bare number"},
  {"zero-norm quaternion", "mount: [1, 0, 0, 0]", "mount: [0, 0, 0, 0]", "[0, 0, 0, 0]",
   "imus[0].mount", "value [0, 0, 0, 0]", "a quaternion [w, x, y, z] of non-zero norm"},
  {"non-unit quaternion", "mount: [1, 0, 0, 0]", "mount: [1, 0, 0, 0.5]", "[1, 0, 0, 0.5]",
   "imus[0].mount", "value [1, 0, 0, 0.5]", "a unit quaternion [w, x, y, z] (norm 1.11803"},
  {"zero rotation axis", "axis: [0, 0, 2]", "axis: [0, 0, 0]", "[0, 0, 0]",
   "segments[1].mount.rotation.axis", "value [0, 0, 0]", "an axis of non-zero norm"},
  {"all coordinates frozen", "frozen: [dL]", "frozen: [dx, dy, dL]", "[dx, dy, dL]",
   "segments[1].frozen", "value [dx, dy, dL]", "at most two frozen coordinates"},
  {"unknown frozen coordinate", "frozen: [dL]", "frozen: [dz]", "dz",
   "segments[1].frozen[0]", "value dz", "a list of distinct coordinates from dx, dy, dL"},
  {"frozen twice", "frozen: [dL]", "frozen: [dL, dL]", "dL]",
   "segments[1].frozen[1]", "value dL", "each coordinate at most once"},
  {"frozen bending on an actuated segment", "    damping: {eta: 0.854 s}\n",
   "    damping: {eta: 0.854 s}\n    frozen: [dx]\n", "[dx]", "segments[0].frozen", "value [dx]",
   "no frozen bending coordinate (dx, dy) on an actuated segment"},
  {"actuated segment without tendons", "    actuated: false\n", "    actuated: true\n",
   "true\n    mount", "segments[1].actuated", "value true",
   "false for a segment that no tendon ends at"},
  {"actuated not a boolean", "    actuated: false\n", "    actuated: maybe\n", "maybe",
   "segments[1].actuated", "value maybe", "true or false"},
  {"quadrature points too few", "quadrature_points: 8", "quadrature_points: 1", "quadrature_points: |1",
   "quadrature_points", "value 1", "an integer in 2..32"},
  {"quadrature points too many", "quadrature_points: 8", "quadrature_points: 33", "33",
   "quadrature_points", "value 33", "an integer in 2..32"},
  {"poisson ratio out of range", "poisson_ratio: 0.45", "poisson_ratio: 0.7", "poisson_ratio: |0.7",
   "segments[1].poisson_ratio", "value 0.7", "a dimensionless number in (-1, 0.5]"},
  {"poisson ratio with a unit", "poisson_ratio: 0.45", "poisson_ratio: 0.45 m", "0.45 m",
   "segments[1].poisson_ratio", "value 0.45 m", "a dimensionless number (got a length)"},
  {"non-physical inertia", "inertia: [5e-5 kg*m^2, 5e-5 kg*m^2, 1e-4 kg*m^2]",
   "inertia: [1e-5 kg*m^2, 1e-5 kg*m^2, 1e-4 kg*m^2]", "[1e-5 kg*m^2",
   "rigid_bodies[0].inertia", "value [1e-5 kg*m^2, 1e-5 kg*m^2, 1e-4 kg*m^2]",
   "a physical inertia: principal moments >= 0"},
  {"inertia wrong size", "inertia: [5e-5 kg*m^2, 5e-5 kg*m^2, 1e-4 kg*m^2]",
   "inertia: [5e-5 kg*m^2]", "[5e-5 kg*m^2]", "rigid_bodies[0].inertia", "value [5e-5 kg*m^2]",
   "a list [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]"},
  {"com bare number", "com: [0 m, 0 m, 1 mm]", "com: [0 m, 0 m, 1]", "1]",
   "rigid_bodies[0].com[2]", "value 1", "a length [m] (bare number"},
  {"max bending above pi", "max_bending: 1.2 rad", "max_bending: 200 deg", "200 deg",
   "workspace.max_bending", "value 200 deg", "an angle in (0, pi] rad"},
  {"positive min elongation", "min_elongation: -15 mm", "min_elongation: 5 mm", "5 mm\n  max",
   "workspace.min_elongation", "value 5 mm", "a length <= 0 m"},
  {"min elongation beyond rest length", "min_elongation: -15 mm", "min_elongation: -100 mm",
   "-100 mm", "workspace.min_elongation", "value -100 mm",
   "a length > -rest_length of every segment (> -0.095 m for segments[0])"},
  {"duplicate segment name", "  - name: B", "  - name: A", "A\n    rest_length: 0.3 m",
   "segments[1].name", "value A", "a name not used by segments[0]"},
  {"segment not a map", "  - name: B\n", "  - B\n  - name: B2\n", "B\n",
   "segments[1]", "value B", "a map with keys name, rest_length"},
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(AllCases,
                         RobotFileRejects,
                         ::testing::ValuesIn(kRejections),
                         [](const ::testing::TestParamInfo<Rejection>& param_info) {
                           std::string name;
                           for (const char c : std::string(param_info.param.label)) {
                             name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           }
                           return name;
                         });

TEST(RobotFileParse, ReportsEveryProblemOnItsOwnLine) {
  std::string text = replaceOnce(kValid, "radius: 0.0325 m", "radius: -0.03 m");
  text = replaceOnce(text, "id: 2", "id: 300");
  const auto r = parseRobotYaml(text, kSource);
  ASSERT_FALSE(r.hasValue());
  std::istringstream lines(r.error().message);
  std::vector<std::string> got;
  for (std::string line; std::getline(lines, line);) got.push_back(line);
  ASSERT_EQ(got.size(), 2U) << r.error().message;
  EXPECT_THAT(got[0],
              StartsWith(fmt::format("test.yaml:{}: field 'segments[1].radius'",
                                     lineColumn(text, "-0.03 m"))));
  EXPECT_THAT(
      got[1],
      StartsWith(fmt::format("test.yaml:{}: field 'motors[1].id'", lineColumn(text, "300"))));
}

TEST(RobotFileParse, YamlSyntaxErrorNamesFileAndLine) {
  const std::string text = replaceOnce(kValid, "mount: [1, 0, 0, 0]", "mount: [1, 0, 0, 0");
  const auto r = parseRobotYaml(text, kSource);
  ASSERT_FALSE(r.hasValue());
  EXPECT_THAT(r.error().message,
              ::testing::MatchesRegex("test\\.yaml:[0-9]+:[0-9]+: YAML syntax error: .+"));
}

TEST(RobotFileParse, RejectsAnEmptySegmentList) {
  const std::string text =
      "name: x\ngravity: [0 m/s^2, 0 m/s^2, -9.81 m/s^2]\nsegments: []\n"
      "workspace: {max_bending: 1 rad, min_elongation: 0 m, max_elongation: 0 m}\n";
  const auto r = parseRobotYaml(text, kSource);
  ASSERT_FALSE(r.hasValue());
  EXPECT_THAT(r.error().message,
              HasSubstr("test.yaml:3:11: field 'segments': value []: expected a non-empty list of "
                        "segments"));
}

TEST(RobotFileParse, NotAMapAtTheTop) {
  for (const std::string text : {"", "just text", "- a\n- b\n"}) {
    const auto r = parseRobotYaml(text, kSource);
    ASSERT_FALSE(r.hasValue()) << text;
    EXPECT_THAT(r.error().message, HasSubstr("field '(document)': value "));
    EXPECT_THAT(r.error().message, StartsWith("test.yaml:1:1: "));
    EXPECT_THAT(r.error().message,
                HasSubstr("expected a map with keys name, description, gravity"));
  }
}

TEST(RobotFileParse, BadFilesUnderTestDataNameTheirPath) {
  const auto dir = sourceRoot() / "tests" / "data" / "robots";
  struct FileCase {
    const char* file;
    const char* needle;  // "<line>:<col>: field ..." after the path
  };
  const std::vector<FileCase> cases{
      {"negative_radius.yaml",
       ":13:13: field 'segments[1].radius': value -0.03 m: expected a length in 0.0001..1 m "
       "(plausible range, docs/model.md §8)"},
      {"tendon_on_passive.yaml",
       ":18:14: field 'tendons[0].segment': value 1: expected an actuated segment"},
  };
  for (const auto& c : cases) {
    const std::string path = (dir / c.file).string();
    const auto r = parseRobotFile(path);
    ASSERT_FALSE(r.hasValue()) << path;
    EXPECT_THAT(r.error().message, HasSubstr(path + c.needle));
  }
}

// ------------------------------------------------------------------------------------------------
// Robustness: random mutations of the built-in SV2 text never crash or throw; rejected files name
// the source on every line, accepted ones satisfy the validated invariants.

void expectValidInvariants(const RobotDescription& r) {
  ASSERT_FALSE(r.segments.empty());
  for (const auto& s : r.segments) {
    EXPECT_TRUE(std::isfinite(s.rest_length) && s.rest_length > 0.0);
    EXPECT_TRUE(std::isfinite(s.radius) && s.radius > 0.0);
    EXPECT_TRUE(std::isfinite(s.mass) && s.mass > 0.0);
    EXPECT_TRUE(std::isfinite(s.youngs_modulus) && s.youngs_modulus > 0.0);
    EXPECT_NE(s.damping_eta.has_value(), s.damping_diagonal.has_value());
    EXPECT_FALSE(s.frozen[0] && s.frozen[1] && s.frozen[2]);
  }
  for (const auto& t : r.tendons) {
    ASSERT_GE(t.segment, 0);
    ASSERT_LT(t.segment, static_cast<int>(r.segments.size()));
    EXPECT_TRUE(r.segments[static_cast<std::size_t>(t.segment)].actuated);
    EXPECT_GE(t.motor, 0);
    EXPECT_LT(t.motor, static_cast<int>(r.motors.size()));
    EXPECT_GE(t.min_tension, 0.0);
  }
  for (std::size_t j = 0; j < r.motors.size(); ++j) {
    EXPECT_GE(r.motors[j].id, 0);
    EXPECT_LE(r.motors[j].id, 252);
    for (std::size_t i = 0; i < j; ++i) EXPECT_NE(r.motors[i].id, r.motors[j].id);
  }
  for (const auto& b : r.rigid_bodies) {
    EXPECT_GE(b.segment, 0);
    EXPECT_LT(b.segment, static_cast<int>(r.segments.size()));
    EXPECT_GT(b.mass, 0.0);
  }
  for (const auto& imu : r.imus) {
    EXPECT_NEAR(imu.mount.norm(), 1.0, 1e-12);
    EXPECT_LT(imu.segment, static_cast<int>(r.segments.size()));
  }
  EXPECT_GE(r.quadrature_points, 2);
  EXPECT_LE(r.quadrature_points, 32);
}

std::string mutate(std::string text, std::mt19937_64& rng) {
  constexpr std::string_view kAlphabet = " :-[]{},#\n\t0123456789.eamgkNs*/^&!|>'\"";
  const auto pick = [&rng](std::size_t n) {
    return n == 0 ? std::size_t{0} : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  switch (pick(7)) {
    case 0: {  // delete a few characters
      const std::size_t at = pick(text.size());
      text.erase(at, 1 + pick(5));
      return text;
    }
    case 1: {  // insert a character
      text.insert(text.begin() + static_cast<std::ptrdiff_t>(pick(text.size() + 1)),
                  kAlphabet[pick(kAlphabet.size())]);
      return text;
    }
    case 2: {  // replace a character
      if (!text.empty()) text[pick(text.size())] = kAlphabet[pick(kAlphabet.size())];
      return text;
    }
    case 3:    // duplicate a line
    case 4:    // delete a line
    case 5: {  // swap two lines
      if (lines.empty()) return text;
      const std::size_t a = pick(lines.size());
      const std::size_t b = pick(lines.size());
      std::vector<std::string> out;
      for (std::size_t i = 0; i < lines.size(); ++i) {
        if (i == a && lines.size() > 1) {
          if (pick(7) == 3) continue;
        }
        out.push_back(lines[i]);
      }
      if (out.size() == lines.size()) {
        if (pick(2) == 0) {
          out.insert(out.begin() + static_cast<std::ptrdiff_t>(a), lines[a]);
        } else {
          std::swap(out[a], out[b]);
        }
      }
      std::string joined;
      for (const auto& l : out) joined += l + '\n';
      return joined;
    }
    default: {  // change a number's sign or magnitude
      const std::size_t at = text.find_first_of("0123456789", pick(text.size()));
      if (at == std::string::npos) return text;
      static constexpr std::array<std::string_view, 6> kReplacements{
          "-", "0", "1e9", "nan", "", "-0"};
      text.insert(at, kReplacements[pick(kReplacements.size())]);
      return text;
    }
  }
}

void runMutations(const std::string& base, std::uint64_t seed, int iterations) {
  std::mt19937_64 rng(seed);
  int accepted = 0;
  int rejected = 0;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    std::string text = base;
    const int rounds = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < rounds; ++k) text = mutate(text, rng);
    std::optional<Expected<RobotDescription>> r;
    ASSERT_NO_THROW(r.emplace(parseRobotYaml(text, "mut.yaml"))) << text;
    if (r->hasValue()) {
      ++accepted;
      expectValidInvariants(**r);
    } else {
      ++rejected;
      std::istringstream lines(r->error().message);
      for (std::string line; std::getline(lines, line);) {
        ASSERT_THAT(line, StartsWith("mut.yaml")) << r->error().message;
      }
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "mutated input:\n" << text;
      return;
    }
  }
  // Both paths must have been exercised (comment and whitespace edits keep files valid).
  EXPECT_GT(accepted, iterations / 30);
  EXPECT_GT(rejected, iterations / 5);
}

TEST(RobotFileRobustness, RandomMutationsOfSv2NeverCrashAndAreReportedOrValid) {
  runMutations(std::string(*builtinRobotYaml("sv2")), 20240611, 1200);
}

TEST(RobotFileRobustness, RandomMutationsOfTheTestRobotNeverCrashAndAreReportedOrValid) {
  runMutations(kValid, 77, 1200);
}

// Found by softshape_fuzz (tests/fuzz): a base or mount offset of 1e9 m or 1e308 m was accepted
// (M lost positive definiteness, G became non-finite), and a motor list whose later entry is a
// bare scalar threw from yaml-cpp inside the duplicate-ID check instead of being reported.
TEST(RobotFileRobustness, FuzzFindingsAreReportedWithTheirPosition) {
  std::string far(*builtinRobotYaml("sv2"));
  const std::string base = "base:\n  translation: [0 m, 0 m, 0 m]";
  ASSERT_NE(far.find(base), std::string::npos);
  far.replace(far.find(base), base.size(), "base:\n  translation: [1e9 m, 0 m, 0 m]");
  auto r = parseRobotYaml(far, "far.yaml");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("far.yaml:37:17: field 'base.translation[0]': value 1e9 m: "
                                   "expected a length in -10..10 m (plausible range"),
            std::string::npos)
      << r.error().message;

  // A motors list cut after its first entry by a bare "-" (a null entry): reported, no exception.
  std::string cut(*builtinRobotYaml("sv1"));
  const std::string m2 = "  - {name: M2,";
  ASSERT_NE(cut.find(m2), std::string::npos);
  cut = cut.substr(0, cut.find(m2)) + "  -";
  auto dup = parseRobotYaml(cut, "cut.yaml");
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().message.find("cut.yaml:"), std::string::npos) << dup.error().message;
  EXPECT_EQ(dup.error().message.find("yaml-cpp"), std::string::npos) << dup.error().message;
}

}  // namespace
}  // namespace softshape
