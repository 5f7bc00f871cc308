#include "cli_common.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <sstream>

#include "softshape/model/robot_file.hpp"

namespace softshape::cli {

Expected<VectorX> parseVector(const std::string& flag,
                              const std::string& text,
                              Index expected_size) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || errno != 0 || !std::isfinite(x)) {
      return Error{"option " + flag + ": item '" + item + "' of '" + text +
                   "' is not a finite number"};
    }
    values.push_back(x);
  }
  if (static_cast<Index>(values.size()) != expected_size) {
    return Error{
        "option " + flag + ": got " + std::to_string(values.size()) + " values in '" + text +
        "', expected " + std::to_string(expected_size) +
        " (one per coordinate: Δx [rad], Δy [rad], δL [m] per segment, frozen ones left out)"};
  }
  VectorX v(expected_size);
  for (Index i = 0; i < expected_size; ++i) v[i] = values[static_cast<std::size_t>(i)];
  return v;
}

namespace {
std::string withUnit(const std::string& text, const std::string& unit) {
  return unit.empty() ? text : text + " " + unit;
}
}  // namespace

CLI::Validator integerIn(long long lo, long long hi, const std::string& unit) {
  std::string expected;
  if (hi == std::numeric_limits<long long>::max())
    expected = withUnit(fmt::format("an integer ≥ {}", lo), unit);
  else
    expected = withUnit(fmt::format("an integer in {}..{}", lo, hi), unit);
  return CLI::Validator(
      [lo, hi, expected](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || end == text.c_str() || *end != '\0' || errno != 0 || v < lo || v > hi)
          return "value '" + text + "': expected " + expected;
        return {};
      },
      "",
      "integerIn");
}

CLI::Validator numberIn(double lo, double hi, const std::string& unit, bool lo_open) {
  std::string expected;
  if (std::isinf(hi))
    expected = withUnit(fmt::format("a finite number {} {:g}", lo_open ? ">" : "≥", lo), unit);
  else
    expected = withUnit(fmt::format("a number in {:g}..{:g}", lo, hi), unit) +
               (lo_open ? fmt::format(" (> {:g})", lo) : std::string());
  return CLI::Validator(
      [lo, hi, lo_open, expected](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        const bool above = lo_open ? v > lo : v >= lo;
        if (text.empty() || end == text.c_str() || *end != '\0' || errno != 0 ||
            !std::isfinite(v) || !above || !(v <= hi))
          return "value '" + text + "': expected " + expected;
        return {};
      },
      "",
      "numberIn");
}

CLI::Validator oneOf(std::vector<std::string> names) {
  std::string expected;
  if (names.size() == 2) {
    expected = names[0] + " or " + names[1];
  } else {
    for (const auto& n : names) expected += (expected.empty() ? "one of " : ", ") + n;
  }
  return CLI::Validator(
      [names, expected](std::string& text) -> std::string {
        if (std::find(names.begin(), names.end(), text) != names.end()) return {};
        return "value '" + text + "': expected " + expected;
      },
      "",
      "oneOf");
}

Expected<Model> loadModel(const std::string& name_or_path) {
  auto description = loadRobot(name_or_path);
  if (!description) return description.error();
  return buildModel(*description);
}

}  // namespace softshape::cli
