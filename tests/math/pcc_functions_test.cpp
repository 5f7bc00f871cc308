#include "softshape/math/pcc_functions.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <gtest/gtest.h>

namespace softshape::math {
namespace {

using Fn = std::function<PccFunction(double)>;

// Reference values by direct trigonometry at moderate Δ where the closed forms are accurate.
TEST(PccFunctions, MatchTrigonometricDefinitions) {
  for (double delta : {0.3, 0.7, 1.2, 2.0, 3.0}) {
    const double u = delta * delta;
    EXPECT_NEAR(alpha(u).value, (1 - std::cos(delta)) / u, 1e-15);
    EXPECT_NEAR(beta(u).value, std::sin(delta) / delta, 1e-15);
    EXPECT_NEAR(gamma(u).value, (delta - std::sin(delta)) / (u * delta), 1e-14);
  }
}

TEST(PccFunctions, ExactAtZero) {
  EXPECT_DOUBLE_EQ(alpha(0.0).value, 0.5);
  EXPECT_DOUBLE_EQ(alpha(0.0).d1, -1.0 / 24.0);
  EXPECT_DOUBLE_EQ(alpha(0.0).d2, 2.0 / 720.0);
  EXPECT_DOUBLE_EQ(beta(0.0).value, 1.0);
  EXPECT_DOUBLE_EQ(beta(0.0).d1, -1.0 / 6.0);
  EXPECT_DOUBLE_EQ(beta(0.0).d2, 2.0 / 120.0);
  EXPECT_DOUBLE_EQ(gamma(0.0).value, 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(gamma(0.0).d1, -1.0 / 120.0);
}

// Derivatives against central differences of the value (and of d1 for d2), away from the switches.
TEST(PccFunctions, DerivativesMatchFiniteDifferences) {
  const Fn fns[] = {alpha, beta, gamma};
  for (const auto& f : fns) {
    for (double u : {1e-4, 0.003, 0.05, 0.3, 0.8, 2.0, 4.0}) {
      const double h = 1e-3 * std::clamp(u, 1e-2, 1.0);  // rounding ~ 1e-15/h, truncation ~ h²
      const double fd1 = (f(u + h).value - f(u - h).value) / (2 * h);
      const double fd2 = (f(u + h).d1 - f(u - h).d1) / (2 * h);
      EXPECT_NEAR(f(u).d1, fd1, 1e-9) << "u=" << u;
      EXPECT_NEAR(f(u).d2, fd2, 1e-9) << "u=" << u;
    }
  }
}

// Value and derivatives are continuous across both switch points: series and closed form agree
// there.
TEST(PccFunctions, ContinuousAcrossSeriesSwitches) {
  const Fn series[] = {alphaSeries, betaSeries, gammaSeries};
  const Fn closed[] = {alphaClosedForm, betaClosedForm, gammaClosedForm};
  const Fn blended[] = {alpha, beta, gamma};
  for (int i = 0; i < 3; ++i) {
    for (double d : {kSeriesThreshold, kSecondDerivativeSeriesThreshold}) {
      const double u = d * d;
      const auto s = series[i](u);
      const auto c = closed[i](u);
      EXPECT_NEAR(s.value, c.value, 1e-13 * std::abs(s.value));
      EXPECT_NEAR(s.d1, c.d1, 1e-9 * std::abs(s.d1));
      // jump of the blended function across the switch
      const auto below = blended[i](u * (1 - 1e-14));
      const auto above = blended[i](u * (1 + 1e-14));
      EXPECT_NEAR(below.value, above.value, 1e-13);
      EXPECT_NEAR(below.d1, above.d1, 1e-10);
      EXPECT_NEAR(below.d2, above.d2, 1e-9);
    }
    // at Δ = 1, where second derivatives switch, the closed form is already accurate
    const auto s1 = series[i](1.0);
    const auto c1 = closed[i](1.0);
    EXPECT_NEAR(s1.d2, c1.d2, 1e-12);
  }
}

// The closed forms lose digits near 0 (docs/model.md §1): the series must be used there.
TEST(PccFunctions, SeriesAvoidsCancellationOfClosedForm) {
  const double u = 1e-8;  // Δ = 1e-4
  EXPECT_NEAR(alpha(u).d1, -1.0 / 24.0 + u / 360.0, 1e-16);
  EXPECT_GT(std::abs(alphaClosedForm(u).d1 - alpha(u).d1), 1e-6);  // the closed form is wrong here
}

// The hot path evaluates the series below Δ = 1 and the closed forms above.
TEST(PccFunctions, AlphaBetaUsesSeriesBelowOneAndClosedFormsAbove) {
  for (double u : {0.0, 1e-3, 0.0099, 0.0101, 0.5, 0.99}) {
    PccFunction a;
    PccFunction b;
    alphaBeta(u, a, b);
    const PccFunction as = alphaSeries(u);
    const PccFunction bs = betaSeries(u);
    // 11 instead of 16 series terms: equal to rounding
    EXPECT_NEAR(a.value, as.value, 1e-16) << u;
    EXPECT_NEAR(a.d1, as.d1, 1e-17) << u;
    EXPECT_NEAR(a.d2, as.d2, 1e-18) << u;
    EXPECT_NEAR(b.value, bs.value, 2e-16) << u;
    EXPECT_NEAR(b.d1, bs.d1, 1e-16) << u;
    EXPECT_NEAR(b.d2, bs.d2, 1e-17) << u;
    // where alpha()/beta() use the exact series too, bit for bit up to the term count
    if (u < kSeriesThreshold * kSeriesThreshold) {
      EXPECT_DOUBLE_EQ(a.value, alpha(u).value);
      EXPECT_DOUBLE_EQ(b.d1, beta(u).d1);
    }
  }
  for (double u : {1.0, 1.01, 3.0, 9.0}) {
    PccFunction a;
    PccFunction b;
    alphaBeta(u, a, b);
    EXPECT_DOUBLE_EQ(a.value, alpha(u).value);
    EXPECT_DOUBLE_EQ(a.d1, alpha(u).d1);
    EXPECT_DOUBLE_EQ(a.d2, alpha(u).d2);
    EXPECT_DOUBLE_EQ(b.value, beta(u).value);
    EXPECT_DOUBLE_EQ(b.d1, beta(u).d1);
    EXPECT_DOUBLE_EQ(b.d2, beta(u).d2);
  }
  // continuous across its own switch at Δ = 1 (the adjacent double below 1 against 1)
  PccFunction a0;
  PccFunction b0;
  PccFunction a1;
  PccFunction b1;
  alphaBeta(std::nextafter(1.0, 0.0), a0, b0);
  alphaBeta(1.0, a1, b1);
  EXPECT_NEAR(a0.value, a1.value, 1e-15);
  EXPECT_NEAR(a0.d1, a1.d1, 1e-15);
  EXPECT_NEAR(a0.d2, a1.d2, 1e-14);
  EXPECT_NEAR(b0.value, b1.value, 1e-15);
  EXPECT_NEAR(b0.d1, b1.d1, 1e-15);
  EXPECT_NEAR(b0.d2, b1.d2, 1e-14);
}

// Between Δ = 0.1 and 1 the series of the hot path is closer to the exact value than the closed
// form: reference by the closed forms in long double.
TEST(PccFunctions, AlphaBetaSeriesIsAccurateBelowOne) {
  for (double u : {0.0101, 0.05, 0.2, 0.6, 0.99}) {
    PccFunction a;
    PccFunction b;
    alphaBeta(u, a, b);
    const long double ul = u;
    const long double d = std::sqrt(ul);
    const long double alpha_ref = (1.0L - std::cos(d)) / ul;
    const long double beta_ref = std::sin(d) / d;
    EXPECT_NEAR(a.value, static_cast<double>(alpha_ref), 2e-16) << u;
    EXPECT_NEAR(b.value, static_cast<double>(beta_ref), 2e-16) << u;
  }
}

}  // namespace
}  // namespace softshape::math
