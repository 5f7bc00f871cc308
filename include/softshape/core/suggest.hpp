#pragma once
// "Did you mean …?" for mistyped names (subcommands, flags, YAML keys): the closest candidate by
// Damerau–Levenshtein distance (optimal string alignment: insertions, deletions, substitutions and
// transpositions of adjacent characters each cost 1).

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace softshape {

/// The edit distance between `a` and `b` (optimal string alignment, case-sensitive).
[[nodiscard]] std::size_t damerauLevenshtein(std::string_view a, std::string_view b);

/// The largest distance at which a candidate still counts as a likely typo of `word`: 1 up to 3
/// characters, 2 up to 6, otherwise 3 (so short words do not match everything).
[[nodiscard]] std::size_t suggestionThreshold(std::string_view word);

/// The candidate closest to `word` within `suggestionThreshold(word)` (the first one on ties), or
/// nothing when no candidate is close enough.
[[nodiscard]] std::optional<std::string> closestMatch(std::string_view word,
                                                      std::span<const std::string> candidates);
[[nodiscard]] std::optional<std::string> closestMatch(std::string_view word,
                                                      std::span<const std::string_view> candidates);

}  // namespace softshape
