#pragma once
// The entire functions of u = Δ² that make the Δ-parameterised PCC maps analytic at Δ = 0
// (docs/model.md §1):
//   α(u) = (1 − cos√u)/u,   β(u) = sin√u/√u,   γ(u) = (√u − sin√u)/u^{3/2}.
// Values and first derivatives use the Taylor series below Δ = √u = 0.1 and the closed forms above;
// second derivatives use the series below Δ = 1 (their closed forms cancel catastrophically near 0:
// eight digits are lost at Δ = 0.1), the closed forms above.

#include <cmath>

#include "softshape/math/dual.hpp"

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

/// α, α', α'' (a[0..2]) and β, β', β'' (b[0..2]) by the 11-term series (exact to rounding below
/// u = 1), for a generic scalar u (double, std::complex<double>, Dual<W>).
template <class T>
void alphaBetaSeriesOf(const T& u, T a[3], T b[3]) noexcept {
  const SeriesTables& ta = alphaSeriesTables();
  const SeriesTables& tb = betaSeriesTables();
  static_assert(SeriesTables::kTerms == 11, "the chains below are written for 11 terms");
  // even and odd coefficients in u² as two independent Horner chains (half the latency of one)
  const T u2 = u * u;
  const auto even_odd = [&u, &u2](const double(&c)[SeriesTables::kTerms]) {
    const T even = ((((c[10] * u2 + c[8]) * u2 + c[6]) * u2 + c[4]) * u2 + c[2]) * u2 + c[0];
    const T odd = (((c[9] * u2 + c[7]) * u2 + c[5]) * u2 + c[3]) * u2 + c[1];
    return even + u * odd;
  };
  a[0] = even_odd(ta.f);
  a[1] = even_odd(ta.d1);
  a[2] = even_odd(ta.d2);
  b[0] = even_odd(tb.f);
  b[1] = even_odd(tb.d1);
  b[2] = even_odd(tb.d2);
}

/// The same by the closed forms from the trigonometric values, derivatives by the recurrences
///   α' = (β/2 − α)/u, α'' = (β'/2 − 2α')/u, β' = (cosΔ − β)/(2u), β'' = (−β/2 − 3β')/(2u).
template <class T>
void alphaBetaClosedOf(const T& u, T a[3], T b[3]) noexcept {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T delta = sqrt(u);
  const T s = sin(delta);
  const T c = cos(delta);
  b[0] = s / delta;
  a[0] = (1.0 - c) / u;
  b[1] = (c - b[0]) / (2.0 * u);
  a[1] = (0.5 * b[0] - a[0]) / u;
  b[2] = (-0.5 * b[0] - 3.0 * b[1]) / (2.0 * u);
  a[2] = (0.5 * b[1] - 2.0 * a[1]) / u;
}

/// alphaBeta for a generic scalar: the series below Δ = 1 (on u's real value), the closed forms at
/// and above. In double it is alphaBeta; on dual or complex numbers it carries the exact
/// derivatives in u (the dynamics derivatives).
template <class T>
void alphaBetaOf(const T& u, T a[3], T b[3]) noexcept {
  if (realValue(u) < kSecondDerivativeSeriesThreshold * kSecondDerivativeSeriesThreshold) {
    alphaBetaSeriesOf(u, a, b);
  } else {
    alphaBetaClosedOf(u, a, b);
  }
}

/// Closed forms only (no series switch), for tests of the switch.
PccFunction alphaClosedForm(double u) noexcept;
PccFunction betaClosedForm(double u) noexcept;
PccFunction gammaClosedForm(double u) noexcept;
/// Series only (accurate for Δ up to about 1.5 rad), for tests of the switch.
PccFunction alphaSeries(double u) noexcept;
PccFunction betaSeries(double u) noexcept;
PccFunction gammaSeries(double u) noexcept;

}  // namespace softshape::math
