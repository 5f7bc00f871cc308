#include "softshape/math/pcc_functions.hpp"

#include <array>
#include <cmath>
#include <cstddef>

namespace softshape::math {
namespace {

constexpr std::size_t kTerms = 16;  // u^15/33! < 1e-36 at u = 2.25: exact to rounding for Δ <= 1.5

// Coefficients c_k of f(u) = Σ_k c_k u^k with c_k = (−1)^k / (2k + offset)!.
constexpr std::array<double, kTerms> seriesCoefficients(int offset) {
  std::array<double, kTerms> c{};
  for (std::size_t k = 0; k < kTerms; ++k) {
    double factorial = 1.0;
    const int n = 2 * static_cast<int>(k) + offset;
    for (int i = 2; i <= n; ++i) factorial *= static_cast<double>(i);
    c[k] = ((k % 2 == 0) ? 1.0 : -1.0) / factorial;
  }
  return c;
}

constexpr auto kAlpha = seriesCoefficients(2);
constexpr auto kBeta = seriesCoefficients(1);
constexpr auto kGamma = seriesCoefficients(3);

// Horner evaluation of f, f', f'' from the first `terms` coefficients.
PccFunction evalSeries(const std::array<double, kTerms>& c,
                       double u,
                       std::size_t terms = kTerms) noexcept {
  double f = 0.0;
  double d1 = 0.0;
  double d2 = 0.0;
  for (std::size_t i = terms; i-- > 0;) {
    const double k = static_cast<double>(i);
    f = f * u + c[i];
    if (i >= 1) d1 = d1 * u + k * c[i];
    if (i >= 2) d2 = d2 * u + k * (k - 1.0) * c[i];
  }
  return {f, d1, d2};
}

// Closed forms (alphaBetaClosedOf) and γ from β by the recurrences
//   γ = (1 − β)/u, γ' = (−β' − γ)/u, γ'' = (−β'' − 2γ')/u.
struct Closed {
  PccFunction a, b, g;
};
Closed closedForms(double u) noexcept {
  double fa[3];
  double fb[3];
  alphaBetaClosedOf(u, fa, fb);
  Closed r;
  r.a = {fa[0], fa[1], fa[2]};
  r.b = {fb[0], fb[1], fb[2]};
  r.g.value = (1.0 - r.b.value) / u;
  r.g.d1 = (-r.b.d1 - r.g.value) / u;
  r.g.d2 = (-r.b.d2 - 2.0 * r.g.d1) / u;
  return r;
}

constexpr double kU1 = kSeriesThreshold * kSeriesThreshold;
constexpr double kU2 = kSecondDerivativeSeriesThreshold * kSecondDerivativeSeriesThreshold;

PccFunction blend(const PccFunction& series, const PccFunction& closed, double u) noexcept {
  PccFunction r = closed;
  if (u < kU1) {
    r.value = series.value;
    r.d1 = series.d1;
  }
  if (u < kU2) r.d2 = series.d2;
  return r;
}

}  // namespace

PccFunction alphaSeries(double u) noexcept {
  return evalSeries(kAlpha, u);
}
PccFunction betaSeries(double u) noexcept {
  return evalSeries(kBeta, u);
}
PccFunction gammaSeries(double u) noexcept {
  return evalSeries(kGamma, u);
}
PccFunction alphaClosedForm(double u) noexcept {
  return closedForms(u).a;
}
PccFunction betaClosedForm(double u) noexcept {
  return closedForms(u).b;
}
PccFunction gammaClosedForm(double u) noexcept {
  return closedForms(u).g;
}

// The hot path (alphaBeta) uses the series for values and both derivatives below Δ = 1 (u < kU2):
// there 11 terms are exact to rounding (the first omitted term of f'' is below 5e-21) and, unlike
// the closed forms, lose no digits to cancellation; no trigonometry is needed. Fixed-size,
// unrolled Horner with the derivative coefficients precomputed.
constexpr std::size_t kTermsBelowOne = static_cast<std::size_t>(SeriesTables::kTerms);
static_assert(kU2 <= 1.0, "kTermsBelowOne assumes the series is used for u < 1 only");

constexpr SeriesTables seriesTables(const std::array<double, kTerms>& c) {
  SeriesTables t{};
  for (std::size_t k = 0; k < kTermsBelowOne; ++k) {
    const double kk = static_cast<double>(k);
    t.f[k] = c[k];
    t.d1[k] = (kk + 1.0) * c[k + 1];
    t.d2[k] = (kk + 2.0) * (kk + 1.0) * c[k + 2];
  }
  return t;
}
constexpr SeriesTables kAlphaTables = seriesTables(kAlpha);
constexpr SeriesTables kBetaTables = seriesTables(kBeta);

const SeriesTables& alphaSeriesTables() noexcept {
  return kAlphaTables;
}
const SeriesTables& betaSeriesTables() noexcept {
  return kBetaTables;
}

void alphaBeta(double u, PccFunction& a, PccFunction& b) noexcept {
  double fa[3];
  double fb[3];
  alphaBetaOf(u, fa, fb);
  a = {fa[0], fa[1], fa[2]};
  b = {fb[0], fb[1], fb[2]};
}

PccFunction alpha(double u) noexcept {
  if (u < kU1) return evalSeries(kAlpha, u);
  if (u >= kU2) return closedForms(u).a;
  return blend(evalSeries(kAlpha, u), closedForms(u).a, u);
}
PccFunction beta(double u) noexcept {
  if (u < kU1) return evalSeries(kBeta, u);
  if (u >= kU2) return closedForms(u).b;
  return blend(evalSeries(kBeta, u), closedForms(u).b, u);
}
PccFunction gamma(double u) noexcept {
  if (u < kU1) return evalSeries(kGamma, u);
  if (u >= kU2) return closedForms(u).g;
  return blend(evalSeries(kGamma, u), closedForms(u).g, u);
}

}  // namespace softshape::math
