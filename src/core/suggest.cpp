#include "softshape/core/suggest.hpp"

#include <algorithm>
#include <vector>

namespace softshape {

std::size_t damerauLevenshtein(std::string_view a, std::string_view b) {
  // Three rows of the (|a|+1) x (|b|+1) table: the transposition looks two rows back.
  const std::size_t m = b.size();
  std::vector<std::size_t> before(m + 1);
  std::vector<std::size_t> previous(m + 1);
  std::vector<std::size_t> current(m + 1);
  for (std::size_t j = 0; j <= m; ++j) previous[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      std::size_t d = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d = std::min(d, before[j - 2] + 1);
      current[j] = d;
    }
    std::swap(before, previous);
    std::swap(previous, current);
  }
  return previous[m];
}

std::size_t suggestionThreshold(std::string_view word) {
  if (word.size() <= 3) return 1;
  if (word.size() <= 6) return 2;
  return 3;
}

namespace {
template <typename String>
std::optional<std::string> closest(std::string_view word, std::span<const String> candidates) {
  const std::size_t threshold = suggestionThreshold(word);
  std::optional<std::string> best;
  std::size_t best_distance = threshold + 1;
  for (const auto& candidate : candidates) {
    const std::size_t d = damerauLevenshtein(word, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = std::string(candidate);
    }
  }
  return best;
}
}  // namespace

std::optional<std::string> closestMatch(std::string_view word,
                                        std::span<const std::string> candidates) {
  return closest(word, candidates);
}

std::optional<std::string> closestMatch(std::string_view word,
                                        std::span<const std::string_view> candidates) {
  return closest(word, candidates);
}

}  // namespace softshape
