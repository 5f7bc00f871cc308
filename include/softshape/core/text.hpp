#pragma once
// Small text helpers shared by every reader of user input (command line, YAML files, logs).

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace softshape {

/// At most `max_bytes` of user input for a message, on one line (line breaks become spaces), cut
/// at a UTF-8 character boundary with "…" appended when longer.
[[nodiscard]] std::string excerpt(std::string_view text, std::size_t max_bytes);

/// A decimal integer as written (optional '+') that fits a long long: "1.0", "1e3", "0x10",
/// "2.5", " 1" and "" are not integers.
[[nodiscard]] std::optional<long long> parseInteger(std::string_view text);

}  // namespace softshape
