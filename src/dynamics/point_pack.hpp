#pragma once
// Eight Gauss points at once (private to the dynamics module). The quadrature of a segment
// evaluates the same local map at every node σ_p; laying the nodes out as lanes of a Pack turns
// each jet operation into one loop over eight doubles that the compiler vectorises, instead of
// eight scalar evaluations. Nodes beyond the rule's count are padded with weight 0.

#include <cstddef>

#include "softshape/core/types.hpp"
#include "softshape/math/pcc_functions.hpp"

namespace softshape::dynamics_detail {

inline constexpr int kLanes = 8;

/// Eight doubles, one per Gauss point.
struct Pack {
  alignas(16) double x[kLanes];

  static Pack constant(double c) noexcept {
    Pack r;
    for (int i = 0; i < kLanes; ++i) r.x[i] = c;
    return r;
  }
  [[nodiscard]] double sum() const noexcept {
    double s = 0.0;
    for (int i = 0; i < kLanes; ++i) s += x[i];
    return s;
  }
  Pack& operator+=(const Pack& b) noexcept {
    for (int i = 0; i < kLanes; ++i) x[i] += b.x[i];
    return *this;
  }
  Pack& operator*=(const Pack& b) noexcept {
    for (int i = 0; i < kLanes; ++i) x[i] *= b.x[i];
    return *this;
  }
};

inline Pack operator+(const Pack& a, const Pack& b) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = a.x[i] + b.x[i];
  return r;
}
inline Pack operator-(const Pack& a, const Pack& b) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = a.x[i] - b.x[i];
  return r;
}
inline Pack operator*(const Pack& a, const Pack& b) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = a.x[i] * b.x[i];
  return r;
}
inline Pack operator*(double s, const Pack& a) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = s * a.x[i];
  return r;
}
inline Pack operator+(double c, const Pack& a) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = c + a.x[i];
  return r;
}
inline Pack operator-(const Pack& a) noexcept {
  Pack r;
  for (int i = 0; i < kLanes; ++i) r.x[i] = -a.x[i];
  return r;
}

/// kinematics::RateJet with one lane per Gauss point: value, gradient in (Δx, Δy, δL), rate and
/// second rate at zero coordinate acceleration.
struct RateJetPack {
  Pack v;
  Pack g[3];
  Pack d;
  Pack dd;
};

/// a · c_k for the coordinate c_k (value c, rate cd, gradient e_k, no acceleration).
inline RateJetPack timesCoordinate(const RateJetPack& a, double c, double cd, int k) noexcept {
  RateJetPack r;
  r.v = c * a.v;
  for (int j = 0; j < 3; ++j) r.g[j] = c * a.g[j];
  r.g[k] += a.v;
  r.d = c * a.d + cd * a.v;
  r.dd = c * a.dd + (2.0 * cd) * a.d;
  return r;
}
inline RateJetPack negate(const RateJetPack& a) noexcept {
  return {-a.v, {-a.g[0], -a.g[1], -a.g[2]}, -a.d, -a.dd};
}
inline RateJetPack oneMinus(const RateJetPack& a) noexcept {
  return {1.0 + (-a.v), {-a.g[0], -a.g[1], -a.g[2]}, -a.d, -a.dd};
}

/// kinematics::Jet with one lane per Gauss point: value, gradient in (Δx, Δy, δL), rate and the
/// gradient of the rate (what the C matrix needs).
struct JetPack {
  Pack v;
  Pack g[3];
  Pack d;
  Pack dg[3];
};

/// a · c_k for the coordinate c_k (value c, rate cd, gradient e_k).
inline JetPack timesCoordinate(const JetPack& a, double c, double cd, int k) noexcept {
  JetPack r;
  r.v = c * a.v;
  for (int j = 0; j < 3; ++j) {
    r.g[j] = c * a.g[j];
    r.dg[j] = c * a.dg[j] + cd * a.g[j];
  }
  r.g[k] += a.v;
  r.dg[k] += a.d;
  r.d = c * a.d + cd * a.v;
  return r;
}
inline JetPack negate(const JetPack& a) noexcept {
  return {-a.v, {-a.g[0], -a.g[1], -a.g[2]}, -a.d, {-a.dg[0], -a.dg[1], -a.dg[2]}};
}
inline JetPack oneMinus(const JetPack& a) noexcept {
  return {1.0 + (-a.v), {-a.g[0], -a.g[1], -a.g[2]}, -a.d, {-a.dg[0], -a.dg[1], -a.dg[2]}};
}

/// The directors R e_x, R e_y (R[i][e]) and translation t of the local map at eight nodes.
template <class JetP>
struct LocalMapPack {
  JetP R[3][2];
  JetP t[3];
};
using LocalRatesPack = LocalMapPack<RateJetPack>;  ///< for C q̇ (bias accelerations)
using LocalJetsPack = LocalMapPack<JetPack>;       ///< for the C matrix

namespace detail {
// Σ_{k<N} c_k w^k by Horner, lane by lane (the lanes are the independent chains).
template <int N>
inline Pack seriesPack(const double (&c)[math::SeriesTables::kTerms], const Pack& w) noexcept {
  static_assert(N >= 1 && N <= math::SeriesTables::kTerms);
  Pack r;
  for (int i = 0; i < kLanes; ++i) {
    double f = c[N - 1];
    for (int k = N - 2; k >= 0; --k) f = f * w.x[i] + c[k];
    r.x[i] = f;
  }
  return r;
}

template <int N>
inline void alphaBetaSeriesPack(const Pack& w, Pack fa[3], Pack fb[3]) noexcept {
  const math::SeriesTables& ta = math::alphaSeriesTables();
  const math::SeriesTables& tb = math::betaSeriesTables();
  fa[0] = seriesPack<N>(ta.f, w);
  fa[1] = seriesPack<N>(ta.d1, w);
  fa[2] = seriesPack<N>(ta.d2, w);
  fb[0] = seriesPack<N>(tb.f, w);
  fb[1] = seriesPack<N>(tb.d1, w);
  fb[2] = seriesPack<N>(tb.d2, w);
}

// α, β and their u-derivatives at w = σ²u: math::alphaBeta's series when every lane is below
// Δ = 1, truncated to what the largest lane needs (the first omitted term of f, f' or f'' is below
// 1e-19 relative: 5 terms for w < 0.01, 8 for w < 0.25, 11 below 1); math::alphaBeta lane by lane
// otherwise.
inline void alphaBetaPack(const Pack& w, Pack fa[3], Pack fb[3]) noexcept {
  double w_max = 0.0;
  for (int i = 0; i < kLanes; ++i) w_max = (w.x[i] > w_max) ? w.x[i] : w_max;
  if (w_max < 0.01) return alphaBetaSeriesPack<5>(w, fa, fb);
  if (w_max < 0.25) return alphaBetaSeriesPack<8>(w, fa, fb);
  if (w_max < 1.0) return alphaBetaSeriesPack<11>(w, fa, fb);
  for (int i = 0; i < kLanes; ++i) {
    math::PccFunction a;
    math::PccFunction b;
    math::alphaBeta(w.x[i], a, b);
    fa[0].x[i] = a.value;
    fa[1].x[i] = a.d1;
    fa[2].x[i] = a.d2;
    fb[0].x[i] = b.value;
    fb[1].x[i] = b.d1;
    fb[2].x[i] = b.d2;
  }
}

// f(u) for the uniform u = Δx² + Δy² (gradient ug = (2Δx, 2Δy, 0), rate ud, second rate udd,
// gradient of the rate udg = (2Δẋ, 2Δẏ, 0)) with lane values f0 and u-derivatives f1, f2.
struct Bend {
  Vector3 ug;
  double ud;
  double udd;
  Vector3 udg;
};
inline void functionOfBend(
    const Bend& u, const Pack& f0, const Pack& f1, const Pack& f2, RateJetPack& r) noexcept {
  r.v = f0;
  r.g[0] = u.ug[0] * f1;
  r.g[1] = u.ug[1] * f1;
  r.g[2] = Pack::constant(0.0);
  r.d = u.ud * f1;
  r.dd = (u.ud * u.ud) * f2 + u.udd * f1;
}
inline void functionOfBend(
    const Bend& u, const Pack& f0, const Pack& f1, const Pack& f2, JetPack& r) noexcept {
  r.v = f0;
  r.g[2] = Pack::constant(0.0);
  r.dg[2] = Pack::constant(0.0);
  for (int j = 0; j < 2; ++j) {
    r.g[j] = u.ug[j] * f1;
    r.dg[j] = (u.ud * u.ug[j]) * f2 + u.udg[j] * f1;
  }
  r.d = u.ud * f1;
}
}  // namespace detail

/// The local PCC map (kinematics::detail::evaluateLocalMap, directors and translation) at eight
/// nodes σ, with RateJets (LocalRatesPack) or Jets (LocalJetsPack).
template <class JetP>
inline void evaluateLocalMapPack(double rest_length,
                                 const Pack& sigma,
                                 const Vector3& c,
                                 const Vector3& cd,
                                 LocalMapPack<JetP>& out) noexcept {
  const double x = c[0];
  const double y = c[1];
  const double len = rest_length + c[2];
  const double u = x * x + y * y;
  const detail::Bend bend{Vector3(2.0 * x, 2.0 * y, 0.0),
                          2.0 * (x * cd[0] + y * cd[1]),
                          2.0 * (cd[0] * cd[0] + cd[1] * cd[1]),
                          Vector3(2.0 * cd[0], 2.0 * cd[1], 0.0)};

  const Pack s2 = sigma * sigma;
  Pack fa[3];
  Pack fb[3];
  detail::alphaBetaPack(u * s2, fa, fb);
  // A(u) = σ²α(σ²u), B(u) = σβ(σ²u) and their u-derivatives, lane by lane.
  const Pack s4 = s2 * s2;
  JetP A;
  JetP B;
  detail::functionOfBend(bend, s2 * fa[0], s4 * fa[1], (s4 * s2) * fa[2], A);
  detail::functionOfBend(bend, sigma * fb[0], (sigma * s2) * fb[1], (sigma * s4) * fb[2], B);

  const JetP Ax = timesCoordinate(A, x, cd[0], 0);
  const JetP Ay = timesCoordinate(A, y, cd[1], 1);
  const JetP Axy = timesCoordinate(Ax, y, cd[1], 1);
  const JetP Bx = timesCoordinate(B, x, cd[0], 0);
  const JetP By = timesCoordinate(B, y, cd[1], 1);
  out.R[0][0] = oneMinus(timesCoordinate(Ax, x, cd[0], 0));
  out.R[1][0] = negate(Axy);
  out.R[2][0] = negate(Bx);
  out.R[0][1] = out.R[1][0];
  out.R[1][1] = oneMinus(timesCoordinate(Ay, y, cd[1], 1));
  out.R[2][1] = negate(By);
  out.t[0] = timesCoordinate(Ax, len, cd[2], 2);
  out.t[1] = timesCoordinate(Ay, len, cd[2], 2);
  out.t[2] = timesCoordinate(B, len, cd[2], 2);
}

}  // namespace softshape::dynamics_detail
