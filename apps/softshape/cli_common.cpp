#include "cli_common.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <optional>
#include <string_view>

#include "softshape/core/text.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::cli {

std::optional<double> parseDecimal(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty() || text.front() == '+' || text.front() == ' ') return std::nullopt;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

namespace {
/// Bad input in a message: at most 40 bytes of it.
constexpr std::size_t kExcerptBytes = 40;
}  // namespace

Expected<VectorX> parseVector(const std::string& flag,
                              const std::string& text,
                              Index expected_size) {
  std::vector<double> values;
  std::size_t start = 0;
  // Every ',' separates two items: "a,b," has an empty third item (refused), not two.
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = std::string_view(text).substr(
        start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto x = parseDecimal(item);
    if (!x) {
      return Error{"option " + flag + ": item '" + excerpt(item, kExcerptBytes) + "' of '" +
                   excerpt(text, kExcerptBytes) + "' is not a finite decimal number"};
    }
    values.push_back(*x);
    if (comma == std::string::npos) break;
    start = comma + 1;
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
        const auto v = parseInteger(text);
        if (!v || *v < lo || *v > hi)
          return "value '" + excerpt(text, kExcerptBytes) + "': expected " + expected;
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
        const auto v = parseDecimal(text);
        const bool above = v && (lo_open ? *v > lo : *v >= lo);
        if (!v || !above || !(*v <= hi))
          return "value '" + excerpt(text, kExcerptBytes) + "': expected " + expected;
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
        return "value '" + excerpt(text, kExcerptBytes) + "': expected " + expected;
      },
      "",
      "oneOf");
}

Status checkOutputFile(const std::string& flag, const std::string& path, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return {};
  if (!fs::is_regular_file(st))
    return Error{fmt::format("option {}: {}: exists and is not a regular file", flag, path)};
  if (!force)
    return Error{fmt::format(
        "option {}: {}: exists; give --force to replace it (or another {})", flag, path, flag)};
  return {};
}

Expected<Model> loadModel(const std::string& name_or_path) {
  auto description = loadRobot(name_or_path);
  if (!description) return description.error();
  return buildModel(*description);
}

}  // namespace softshape::cli
