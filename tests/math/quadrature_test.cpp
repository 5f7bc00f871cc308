#include "softshape/math/quadrature.hpp"

#include <cmath>
#include <gtest/gtest.h>

namespace softshape::math {
namespace {

TEST(GaussLegendre, IntegratesPolynomialsOfDegree2nMinus1Exactly) {
  for (int n : {1, 2, 3, 5, 8, 16, 32}) {
    const auto rule = gaussLegendre01(n);
    double sum_w = 0;
    for (double w : rule.weights) sum_w += w;
    EXPECT_NEAR(sum_w, 1.0, 1e-14);
    for (int degree = 0; degree <= 2 * n - 1; ++degree) {
      double integral = 0;
      for (std::size_t g = 0; g < rule.nodes.size(); ++g) {
        integral += rule.weights[g] * std::pow(rule.nodes[g], degree);
      }
      EXPECT_NEAR(integral, 1.0 / (degree + 1), 1e-14) << "n=" << n << " degree=" << degree;
    }
    if (n > 5) continue;  // for larger n the degree-2n error is below rounding
    // and not one degree more: the rule is not exact for σ^{2n}
    double integral = 0;
    for (std::size_t g = 0; g < rule.nodes.size(); ++g) {
      integral += rule.weights[g] * std::pow(rule.nodes[g], 2 * n);
    }
    EXPECT_GT(std::abs(integral - 1.0 / (2 * n + 1)), 1e-6);
  }
}

TEST(GaussLegendre, NodesAscendingInsideUnitInterval) {
  const auto rule = gaussLegendre01(8);
  for (std::size_t g = 0; g < rule.nodes.size(); ++g) {
    EXPECT_GT(rule.nodes[g], 0.0);
    EXPECT_LT(rule.nodes[g], 1.0);
    if (g > 0) {
      EXPECT_GT(rule.nodes[g], rule.nodes[g - 1]);
    }
  }
}

}  // namespace
}  // namespace softshape::math
