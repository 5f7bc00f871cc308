#pragma once
// Shared helpers of the softshape command-line tool (thin: parsing and printing only).

#include <CLI/CLI.hpp>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape::cli {

/// A finite decimal number ("1", "-2.5", "+3e-4"): no hex, no spaces, no inf or nan; nullopt
/// otherwise. The number syntax of every numeric flag.
[[nodiscard]] std::optional<double> parseDecimal(std::string_view text);

/// Parses "a,b,c" into numbers; the error names the flag, the item and the expected count.
Expected<VectorX> parseVector(const std::string& flag,
                              const std::string& text,
                              Index expected_size);

/// Range checks of numeric flags (CLI11 validators, so a bad value fails the parse with exit code 2
/// and "option --flag: value '<text>': expected <range>"; a non-number fails the same way).
/// An integer in lo..hi, e.g. integerIn(1) → "expected an integer ≥ 1".
CLI::Validator integerIn(long long lo,
                         long long hi = std::numeric_limits<long long>::max(),
                         const std::string& unit = "");
/// A finite number > lo (lo_open) or ≥ lo, and ≤ hi, e.g. numberIn(0, inf, "s", true) →
/// "expected a finite number > 0 s".
CLI::Validator numberIn(double lo,
                        double hi = std::numeric_limits<double>::infinity(),
                        const std::string& unit = "",
                        bool lo_open = false);

/// One of `names`: "value '<text>': expected a or b" (three or more: "expected one of a, b, c").
CLI::Validator oneOf(std::vector<std::string> names);

/// The overwrite policy of an output file given with `flag`: an existing regular file is refused
/// unless `force` ("option --out: run.csv: exists; give --force to replace it"), an existing path
/// that is not a regular file (a folder, a device) always. Checked before anything runs.
[[nodiscard]] Status checkOutputFile(const std::string& flag, const std::string& path, bool force);

/// Loads a built-in robot by name or a robot file by path and builds its Model.
Expected<Model> loadModel(const std::string& name_or_path);

}  // namespace softshape::cli
