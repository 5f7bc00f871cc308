#include "softshape/math/quadrature.hpp"

#include <cmath>
#include <numbers>

#include "softshape/core/assert.hpp"

namespace softshape::math {

GaussLegendre gaussLegendre01(int n) {
  SOFTSHAPE_DEMAND(n >= 1 && n <= 64);
  GaussLegendre rule;
  rule.nodes.resize(static_cast<std::size_t>(n));
  rule.weights.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    // Newton on P_n from the Tricomi initial guess; roots on [−1, 1] mapped to [0, 1].
    double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0;
      double p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = (n == 1) ? x : p1;
      const double pm = (n == 1) ? 1.0 : p0;
      dp = n * (x * pn - pm) / (x * x - 1.0);
      const double dx = pn / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    const auto idx = static_cast<std::size_t>(n - 1 - i);  // ascending nodes
    rule.nodes[idx] = 0.5 * (x + 1.0);
    rule.weights[idx] = 1.0 / ((1.0 - x * x) * dp * dp);  // (2/((1−x²)P'²)) · ½
  }
  return rule;
}

}  // namespace softshape::math
