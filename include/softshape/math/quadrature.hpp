#pragma once
// Gauss–Legendre quadrature on [0, 1].

#include <vector>

namespace softshape::math {

/// Nodes σ_g in (0, 1) and weights w_g (Σ w_g = 1) of the n-point Gauss–Legendre rule on [0, 1];
/// exact for polynomials of degree 2n − 1. n in [1, 64].
struct GaussLegendre {
  std::vector<double> nodes;
  std::vector<double> weights;
};
GaussLegendre gaussLegendre01(int n);

}  // namespace softshape::math
