#include "softshape/core/suggest.hpp"

#include <gtest/gtest.h>
#include <string>
#include <string_view>
#include <vector>

namespace softshape {
namespace {

TEST(DamerauLevenshtein, CountsInsertionsDeletionsSubstitutionsAndTranspositions) {
  EXPECT_EQ(damerauLevenshtein("", ""), 0U);
  EXPECT_EQ(damerauLevenshtein("abc", ""), 3U);
  EXPECT_EQ(damerauLevenshtein("", "abc"), 3U);
  EXPECT_EQ(damerauLevenshtein("simulate", "simulate"), 0U);
  EXPECT_EQ(damerauLevenshtein("simulat", "simulate"), 1U);        // deletion
  EXPECT_EQ(damerauLevenshtein("--durration", "--duration"), 1U);  // insertion
  EXPECT_EQ(damerauLevenshtein("radxus", "radius"), 1U);           // substitution
  EXPECT_EQ(damerauLevenshtein("smiulate", "simulate"), 1U);       // adjacent transposition
  EXPECT_EQ(damerauLevenshtein("kitten", "sitting"), 3U);
  EXPECT_EQ(damerauLevenshtein("ca", "abc"), 3U);  // optimal string alignment, not unrestricted
}

TEST(DamerauLevenshtein, IsSymmetric) {
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{
           {"experiment", "expreiment"}, {"tune", "tnue"}, {"--jobs", "--job"}, {"a", "xyz"}}) {
    EXPECT_EQ(damerauLevenshtein(a, b), damerauLevenshtein(b, a)) << a << " / " << b;
  }
}

TEST(ClosestMatch, SuggestsTheNearestCandidateWithinTheThreshold) {
  const std::vector<std::string> commands{
      "model", "simulate", "experiment", "tune", "identify", "run", "emulate"};
  EXPECT_EQ(closestMatch("simulat", commands), "simulate");
  EXPECT_EQ(closestMatch("expriment", commands), "experiment");
  EXPECT_EQ(closestMatch("tnue", commands), "tune");
  EXPECT_EQ(closestMatch("emualte", commands), "emulate");
  EXPECT_FALSE(closestMatch("plot", commands));
  EXPECT_FALSE(closestMatch("xyz", commands));
  EXPECT_FALSE(closestMatch("simulate", std::span<const std::string>{}));
}

TEST(ClosestMatch, ShortWordsNeedACloserMatch) {
  const std::vector<std::string> flags{"--q", "--qdot", "-j"};
  EXPECT_EQ(suggestionThreshold("abc"), 1U);
  EXPECT_EQ(suggestionThreshold("abcdef"), 2U);
  EXPECT_EQ(suggestionThreshold("abcdefg"), 3U);
  EXPECT_EQ(closestMatch("-k", flags), "-j");
  EXPECT_FALSE(closestMatch("ab", std::vector<std::string>{"xy"}));
  EXPECT_EQ(closestMatch("--qdt", flags), "--qdot");
}

TEST(ClosestMatch, TakesTheFirstOnTiesAndAcceptsStringViews) {
  const std::vector<std::string_view> keys{"rate", "gate", "date"};
  EXPECT_EQ(closestMatch("bate", keys), "rate");
  EXPECT_EQ(closestMatch("dat", keys), "date");
}

}  // namespace
}  // namespace softshape
