#pragma once
// Robot description files (robots/*.yaml, format reference robots/README.md): parsing, unit
// conversion and validation into the plain-data RobotDescription (description.hpp).
// Setup tier only: functions allocate and return Expected/Error; they never throw on bad input.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/model/description.hpp"

namespace softshape {

/// Physical dimension as integer exponents of (metre, kilogram, second, ampere, radian).
/// The radian is kept as its own base so that N·m/rad (stiffness) and N·m (torque) differ.
struct Dimension {
  int length{0};
  int mass{0};
  int time{0};
  int current{0};
  int angle{0};
  friend constexpr bool operator==(const Dimension&, const Dimension&) = default;
};

/// The dimensions the robot file uses.
namespace dims {
inline constexpr Dimension kDimensionless{};
inline constexpr Dimension kLength{1, 0, 0, 0, 0};                 ///< m
inline constexpr Dimension kMass{0, 1, 0, 0, 0};                   ///< kg
inline constexpr Dimension kTime{0, 0, 1, 0, 0};                   ///< s
inline constexpr Dimension kCurrent{0, 0, 0, 1, 0};                ///< A
inline constexpr Dimension kAngle{0, 0, 0, 0, 1};                  ///< rad
inline constexpr Dimension kFrequency{0, 0, -1, 0, 0};             ///< Hz (1/s)
inline constexpr Dimension kAngularVelocity{0, 0, -1, 0, 1};       ///< rad/s
inline constexpr Dimension kAcceleration{1, 0, -2, 0, 0};          ///< m/s^2
inline constexpr Dimension kForce{1, 1, -2, 0, 0};                 ///< N
inline constexpr Dimension kTorque{2, 1, -2, 0, 0};                ///< N*m
inline constexpr Dimension kPressure{-1, 1, -2, 0, 0};             ///< Pa
inline constexpr Dimension kTorqueConstant{2, 1, -2, -1, 0};       ///< N*m/A
inline constexpr Dimension kInertia{2, 1, 0, 0, 0};                ///< kg*m^2
inline constexpr Dimension kRotationalDamping{2, 1, -1, 0, -1};    ///< N*m*s/rad
inline constexpr Dimension kLinearDamping{0, 1, -1, 0, 0};         ///< N*s/m
inline constexpr Dimension kRotationalStiffness{2, 1, -2, 0, -1};  ///< N*m/rad
inline constexpr Dimension kLinearStiffness{0, 1, -2, 0, 0};       ///< N/m
}  // namespace dims

/// A quantity converted to SI.
struct Quantity {
  double value{};  ///< in the SI unit of `dimension`
  Dimension dimension{};
};

/// Parses "<number> <unit>" (space optional), e.g. "95 mm", "0.367 MPa", "32 rpm", "2.6 N*m/A",
/// "9.81 m/s^2", into SI. Units: m, g, s, A, N, Pa, rad, Hz with SI prefixes u/µ, m, c, k, M, G
/// (kg = k+g), plus deg, rpm, min; products with '*' (or '·'), one '/' (everything after it is in
/// the denominator), integer powers with '^'. A bare number has the dimensionless dimension.
/// The error message gives only the reason (no file context), e.g. "unknown unit 'mmm'".
[[nodiscard]] Expected<Quantity> parseQuantity(std::string_view text);

/// parseQuantity(), then requires `expected`; a bare number is rejected unless `expected` is
/// dimensionless. Rejects NaN and infinities.
[[nodiscard]] Expected<double> parseQuantityAs(std::string_view text, Dimension expected);

/// "a length", "a pressure", ... (or "a quantity in <unit>") for messages.
[[nodiscard]] std::string dimensionNoun(Dimension dimension);

/// The SI unit spelled as in robot files: "m", "Pa", "N*m/rad", "kg*m^2", ...; "" if dimensionless.
[[nodiscard]] std::string siUnit(Dimension dimension);

/// Parses and validates a robot file given as text. `source_name` prefixes every message
/// ("<source>:<line>:<col>: field '<path>': value <v>: expected <what>"), one line per problem.
/// Sets RobotDescription::source = source_name.
[[nodiscard]] Expected<RobotDescription> parseRobotYaml(const std::string& text,
                                                        const std::string& source_name);

/// Reads `path` and calls parseRobotYaml(text, path).
[[nodiscard]] Expected<RobotDescription> parseRobotFile(const std::string& path);

/// A built-in robot name (see listBuiltinRobots(); embedded in the library, works from any working
/// directory and after install) or else a path to a robot file. Built-in names win over files.
[[nodiscard]] Expected<RobotDescription> loadRobot(const std::string& name_or_path);

/// Names of the built-in robots, sorted ("sv1", "sv2").
[[nodiscard]] std::vector<std::string> listBuiltinRobots();

/// The embedded YAML text of a built-in robot, or nullopt for an unknown name.
[[nodiscard]] std::optional<std::string_view> builtinRobotYaml(std::string_view name);

}  // namespace softshape
