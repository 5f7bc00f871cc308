#include "softshape/control/saturation.hpp"

#include <cmath>

namespace softshape::control {

double saturate(SaturationKind kind, int p, double y) noexcept {
  if (kind == SaturationKind::kTanh) return std::tanh(y);
  const double a = std::abs(y);
  const double pd = static_cast<double>(p);
  if (a <= 1.0) return y / std::pow(1.0 + std::pow(a, pd), 1.0 / pd);
  // |y| > 1: y / (|y| (1 + |y|^−p)^{1/p}) avoids overflow of |y|^p for large p or y.
  return std::copysign(1.0, y) / std::pow(1.0 + std::pow(a, -pd), 1.0 / pd);
}

double saturateDerivative(SaturationKind kind, int p, double y) noexcept {
  if (kind == SaturationKind::kTanh) {
    const double t = std::tanh(y);
    return 1.0 - t * t;
  }
  const double a = std::abs(y);
  const double pd = static_cast<double>(p);
  if (a <= 1.0) return std::pow(1.0 + std::pow(a, pd), -(pd + 1.0) / pd);
  // (1 + a^p)^{−(p+1)/p} = a^{−(p+1)} (1 + a^{−p})^{−(p+1)/p}
  return std::pow(a, -(pd + 1.0)) * std::pow(1.0 + std::pow(a, -pd), -(pd + 1.0) / pd);
}

double saturateScaled(SaturationKind kind, int p, double gamma, double y) noexcept {
  return saturate(kind, p, gamma * y) / gamma;
}

double saturateScaledDerivative(SaturationKind kind, int p, double gamma, double y) noexcept {
  return saturateDerivative(kind, p, gamma * y);
}

}  // namespace softshape::control
