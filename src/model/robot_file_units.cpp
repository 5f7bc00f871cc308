// Unit parser of the robot file format: "<number> <unit>" → SI (robot_file.hpp).

#include <array>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <string_view>
#include <system_error>

#include "softshape/model/robot_file.hpp"

namespace softshape {
namespace {

struct UnitSymbol {
  std::string_view symbol;
  double scale;  // SI value of one unit
  Dimension dimension;
  bool prefixable;
};

constexpr double kPi = std::numbers::pi;

constexpr std::array kSymbols{
    UnitSymbol{"m", 1.0, dims::kLength, true},
    UnitSymbol{"g", 1e-3, dims::kMass, true},
    UnitSymbol{"s", 1.0, dims::kTime, true},
    UnitSymbol{"A", 1.0, dims::kCurrent, true},
    UnitSymbol{"N", 1.0, dims::kForce, true},
    UnitSymbol{"Pa", 1.0, dims::kPressure, true},
    UnitSymbol{"rad", 1.0, dims::kAngle, true},
    UnitSymbol{"Hz", 1.0, dims::kFrequency, true},
    UnitSymbol{"deg", kPi / 180.0, dims::kAngle, false},
    UnitSymbol{"rpm", 2.0 * kPi / 60.0, dims::kAngularVelocity, false},
    UnitSymbol{"min", 60.0, dims::kTime, false},
};

struct Prefix {
  std::string_view text;
  double scale;
};

constexpr std::array kPrefixes{
    Prefix{"\xC2\xB5", 1e-6},  // µ (micro sign)
    Prefix{"\xCE\xBC", 1e-6},  // μ (Greek mu)
    Prefix{"u", 1e-6},
    Prefix{"m", 1e-3},
    Prefix{"c", 1e-2},
    Prefix{"k", 1e3},
    Prefix{"M", 1e6},
    Prefix{"G", 1e9},
};

struct NamedDimension {
  Dimension dimension;
  std::string_view noun;
  std::string_view unit;
};

constexpr std::array kNamed{
    NamedDimension{dims::kDimensionless, "a dimensionless number", ""},
    NamedDimension{dims::kLength, "a length", "m"},
    NamedDimension{dims::kMass, "a mass", "kg"},
    NamedDimension{dims::kTime, "a time", "s"},
    NamedDimension{dims::kCurrent, "a current", "A"},
    NamedDimension{dims::kAngle, "an angle", "rad"},
    NamedDimension{dims::kFrequency, "a frequency", "Hz"},
    NamedDimension{dims::kAngularVelocity, "an angular velocity", "rad/s"},
    NamedDimension{dims::kAcceleration, "an acceleration", "m/s^2"},
    NamedDimension{dims::kForce, "a force", "N"},
    NamedDimension{dims::kTorque, "a torque", "N*m"},
    NamedDimension{dims::kPressure, "a pressure", "Pa"},
    NamedDimension{dims::kTorqueConstant, "a torque constant", "N*m/A"},
    NamedDimension{dims::kInertia, "a moment of inertia", "kg*m^2"},
    NamedDimension{dims::kRotationalDamping, "a rotational damping", "N*m*s/rad"},
    NamedDimension{dims::kLinearDamping, "a linear damping", "N*s/m"},
    NamedDimension{dims::kRotationalStiffness, "a rotational stiffness", "N*m/rad"},
    NamedDimension{dims::kLinearStiffness, "a linear stiffness", "N/m"},
};

Dimension scaled(Dimension d, int power) {
  return {d.length * power, d.mass * power, d.time * power, d.current * power, d.angle * power};
}

Dimension sum(Dimension a, Dimension b) {
  return {a.length + b.length,
          a.mass + b.mass,
          a.time + b.time,
          a.current + b.current,
          a.angle + b.angle};
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// One symbol without exponent, e.g. "mm", "kPa", "rpm".
bool lookupSymbol(std::string_view text, double& scale, Dimension& dimension) {
  for (const auto& s : kSymbols) {
    if (text == s.symbol) {
      scale = s.scale;
      dimension = s.dimension;
      return true;
    }
  }
  for (const auto& p : kPrefixes) {
    if (text.size() <= p.text.size() || text.substr(0, p.text.size()) != p.text) continue;
    const std::string_view rest = text.substr(p.text.size());
    for (const auto& s : kSymbols) {
      if (s.prefixable && rest == s.symbol) {
        scale = p.scale * s.scale;
        dimension = s.dimension;
        return true;
      }
    }
  }
  return false;
}

// A factor "sym" or "sym^k" (k a signed integer, |k| <= 9).
Expected<Quantity> parseFactor(std::string_view factor) {
  int power = 1;
  std::string_view symbol = factor;
  if (const auto caret = factor.find('^'); caret != std::string_view::npos) {
    symbol = factor.substr(0, caret);
    const std::string_view exponent = factor.substr(caret + 1);
    int value = 0;
    const char* first = exponent.data();
    const char* last = exponent.data() + exponent.size();
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (exponent.empty() || ec != std::errc{} || ptr != last || value < -9 || value > 9 ||
        value == 0) {
      return Error{fmt::format("bad exponent in unit factor '{}'", factor)};
    }
    power = value;
  }
  double scale = 1.0;
  Dimension dimension{};
  if (!lookupSymbol(symbol, scale, dimension)) {
    return Error{fmt::format("unknown unit '{}'", symbol)};
  }
  return Quantity{std::pow(scale, power), scaled(dimension, power)};
}

// Factors separated by '*' or '·' (U+00B7).
Expected<Quantity> parseProduct(std::string_view text, std::string_view whole) {
  Quantity result{1.0, {}};
  if (text == "1") return result;
  while (true) {
    std::size_t cut = std::string_view::npos;
    std::size_t cut_len = 0;
    if (const auto star = text.find('*'); star != std::string_view::npos) {
      cut = star;
      cut_len = 1;
    }
    if (const auto dot = text.find("\xC2\xB7"); dot != std::string_view::npos && dot < cut) {
      cut = dot;
      cut_len = 2;
    }
    const std::string_view factor = text.substr(0, cut);
    if (factor.empty()) return Error{fmt::format("malformed unit '{}'", whole)};
    auto q = parseFactor(factor);
    if (!q) return q.error();
    result.value *= q->value;
    result.dimension = sum(result.dimension, q->dimension);
    if (cut == std::string_view::npos) break;
    text.remove_prefix(cut + cut_len);
  }
  return result;
}

Expected<Quantity> parseUnit(std::string_view unit) {
  for (const char c : unit) {
    if (c == ' ' || c == '\t') return Error{fmt::format("malformed unit '{}' (no spaces)", unit)};
  }
  const auto slash = unit.find('/');
  if (slash == std::string_view::npos) return parseProduct(unit, unit);
  if (unit.find('/', slash + 1) != std::string_view::npos) {
    return Error{fmt::format("malformed unit '{}' (at most one '/')", unit)};
  }
  auto numerator = parseProduct(unit.substr(0, slash), unit);
  if (!numerator) return numerator.error();
  auto denominator = parseProduct(unit.substr(slash + 1), unit);
  if (!denominator) return denominator.error();
  return Quantity{numerator->value / denominator->value,
                  sum(numerator->dimension, scaled(denominator->dimension, -1))};
}

std::string genericUnit(Dimension d) {
  std::string out;
  const auto add = [&out](std::string_view symbol, int power) {
    if (power == 0) return;
    if (!out.empty()) out += '*';
    out += symbol;
    if (power != 1) out += fmt::format("^{}", power);
  };
  add("kg", d.mass);
  add("m", d.length);
  add("s", d.time);
  add("A", d.current);
  add("rad", d.angle);
  return out;
}

}  // namespace

Expected<Quantity> parseQuantity(std::string_view text) {
  text = trim(text);
  if (text.empty()) return Error{"empty value"};
  bool negative = false;
  std::string_view number = text;
  if (number.front() == '+' || number.front() == '-') {
    negative = number.front() == '-';
    number.remove_prefix(1);
  }
  if (!number.empty() && (number.front() == '+' || number.front() == '-')) {
    return Error{"not a number"};
  }
  double value = 0.0;
  const char* first = number.data();
  const char* last = number.data() + number.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) return Error{"number out of range"};
  if (ec != std::errc{} || ptr == first) return Error{"not a number"};
  if (!std::isfinite(value)) return Error{"not a finite number"};
  if (negative) value = -value;
  const std::string_view unit = trim(std::string_view(ptr, static_cast<std::size_t>(last - ptr)));
  if (unit.empty()) return Quantity{value, dims::kDimensionless};
  auto u = parseUnit(unit);
  if (!u) return u.error();
  const double si = value * u->value;
  if (!std::isfinite(si)) return Error{"number out of range"};
  return Quantity{si, u->dimension};
}

Expected<double> parseQuantityAs(std::string_view text, Dimension expected) {
  auto q = parseQuantity(text);
  if (!q) return q.error();
  if (q->dimension == expected) return q->value;
  if (q->dimension == dims::kDimensionless) {
    return Error{
        fmt::format("bare number: a unit is required, e.g. '{} {}'", trim(text), siUnit(expected))};
  }
  return Error{fmt::format("got {}", dimensionNoun(q->dimension))};
}

std::string dimensionNoun(Dimension dimension) {
  for (const auto& n : kNamed) {
    if (n.dimension == dimension) return std::string(n.noun);
  }
  return fmt::format("a quantity in {}", genericUnit(dimension));
}

std::string siUnit(Dimension dimension) {
  for (const auto& n : kNamed) {
    if (n.dimension == dimension) return std::string(n.unit);
  }
  return genericUnit(dimension);
}

}  // namespace softshape
