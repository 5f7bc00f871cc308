#pragma once
// The entire functions of u = Δ² that make the Δ-parameterised PCC maps analytic at Δ = 0
// (docs/model.md §1):
//   α(u) = (1 − cos√u)/u,   β(u) = sin√u/√u,   γ(u) = (√u − sin√u)/u^{3/2}.
// Values and first derivatives use the Taylor series below Δ = √u = 0.1 and the closed forms above;
// second derivatives use the series below Δ = 1 (their closed forms cancel catastrophically near 0:
// eight digits are lost at Δ = 0.1), the closed forms above.

namespace softshape::math {

/// Below this bending angle [rad] values and first derivatives are evaluated by series.
inline constexpr double kSeriesThreshold = 0.1;
/// Below this bending angle [rad] second derivatives are evaluated by series.
inline constexpr double kSecondDerivativeSeriesThreshold = 1.0;

/// f(u), f'(u) = df/du and f''(u) = d²f/du² of one of the PCC functions.
struct PccFunction {
  double value{};
  double d1{};
  double d2{};
};

/// α(u) and its derivatives; u = Δ² >= 0.
PccFunction alpha(double u) noexcept;
/// β(u) and its derivatives; u = Δ² >= 0.
PccFunction beta(double u) noexcept;
/// γ(u) and its derivatives; u = Δ² >= 0 (γ gives the centre of mass of a segment).
PccFunction gamma(double u) noexcept;

/// α and β together for the kinematics hot path: the series for values and both derivatives below
/// Δ = 1 (exact to rounding there, no trigonometry, no cancellation), the closed forms at and
/// above. Agrees with alpha()/beta() to the rounding of their closed forms between Δ = 0.1 and 1.
void alphaBeta(double u, PccFunction& a, PccFunction& b) noexcept;

/// The series alphaBeta evaluates below Δ = 1: coefficients of f, f' and f'' in powers of u (11
/// terms each), for vectorised evaluations of the same series (dynamics quadrature).
struct SeriesTables {
  static constexpr int kTerms = 11;
  double f[kTerms];
  double d1[kTerms];
  double d2[kTerms];
};
const SeriesTables& alphaSeriesTables() noexcept;
const SeriesTables& betaSeriesTables() noexcept;

/// Closed forms only (no series switch), for tests of the switch.
PccFunction alphaClosedForm(double u) noexcept;
PccFunction betaClosedForm(double u) noexcept;
PccFunction gammaClosedForm(double u) noexcept;
/// Series only (accurate for Δ up to about 1.5 rad), for tests of the switch.
PccFunction alphaSeries(double u) noexcept;
PccFunction betaSeries(double u) noexcept;
PccFunction gammaSeries(double u) noexcept;

}  // namespace softshape::math
