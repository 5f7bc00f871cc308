#pragma once
// Saturation functions of the P-SatI-D law (thesis eq. 20, docs/model.md §7):
//   s_t(y) = tanh y,   s_p(y) = y / (1 + |y|^p)^{1/p}  (p ∈ ℤ⁺),
// both odd, s(0) = 0, 0 < s'(y) ≤ s'(0) = 1, |s(y)| < 1; s_p → clamp(y, ±1) as p → ∞.
// Unit-aware form per coordinate: s_γ(y) = s(γ y)/γ, so |s_γ| < 1/γ and s_γ'(0) = 1
// (γ in 1/rad for Δx, Δy and 1/m for δL).

namespace softshape::control {

enum class SaturationKind {
  kTanh,        ///< s_t(y) = tanh y
  kPolynomial,  ///< s_p(y) = y / (1 + |y|^p)^{1/p}
};

/// s(y); `p` (≥ 1) is only used by kPolynomial.
[[nodiscard]] double saturate(SaturationKind kind, int p, double y) noexcept;
/// s'(y): 1 − tanh² y, or (1 + |y|^p)^{−(p+1)/p}.
[[nodiscard]] double saturateDerivative(SaturationKind kind, int p, double y) noexcept;
/// s_γ(y) = s(γ y)/γ with γ > 0.
[[nodiscard]] double saturateScaled(SaturationKind kind, int p, double gamma, double y) noexcept;
/// s_γ'(y) = s'(γ y).
[[nodiscard]] double saturateScaledDerivative(SaturationKind kind,
                                              int p,
                                              double gamma,
                                              double y) noexcept;

}  // namespace softshape::control
