#pragma once
// Local PCC map of one segment at material coordinate σ, with first derivatives in its own three
// coordinates (Δx, Δy, δL) and the time derivatives along a local velocity (docs/model.md §1):
//   R(σ) = I − A·P + B·Q,  t(σ) = (L0 + δL)(A Δx, A Δy, B),  A = σ²α(σ²u), B = σβ(σ²u), u = Δx² +
//   Δy².
// Every quantity is a Jet: value, gradient in (Δx, Δy, δL), time derivative, and the gradient of
// the time derivative — exactly what Jacobians J and their rates J̇ need. Used by kinematics and
// dynamics.

#include <type_traits>

#include "softshape/core/types.hpp"
#include "softshape/math/pcc_functions.hpp"

namespace softshape::kinematics {

/// Value, ∂/∂(Δx, Δy, δL), d/dt and ∂/∂(Δx, Δy, δL) of d/dt of a scalar function of the local
/// coordinates.
struct Jet {
  double v{};
  Vector3 g{Vector3::Zero()};
  double d{};
  Vector3 dg{Vector3::Zero()};
};

inline Jet operator*(const Jet& a, const Jet& b) noexcept {
  return {a.v * b.v,
          a.v * b.g + b.v * a.g,
          a.v * b.d + b.v * a.d,
          a.d * b.g + a.v * b.dg + b.d * a.g + b.v * a.dg};
}
inline Jet operator*(double s, const Jet& a) noexcept {
  return {s * a.v, s * a.g, s * a.d, s * a.dg};
}
inline Jet operator-(const Jet& a) noexcept {
  return {-a.v, -a.g, -a.d, -a.dg};
}
inline Jet operator+(double c, const Jet& a) noexcept {
  return {c + a.v, a.g, a.d, a.dg};
}
/// a · c_k for the coordinate jet c_k = (c, e_k, cd, 0): the product without the multiplications
/// by the constant 0/1 entries (which IEEE arithmetic does not let the compiler drop).
inline Jet timesCoordinate(const Jet& a, double c, double cd, int k) noexcept {
  Jet r{a.v * c, c * a.g, a.v * cd + c * a.d, c * a.dg + cd * a.g};
  r.g[k] += a.v;
  r.dg[k] += a.d;
  return r;
}

/// Value, ∂/∂(Δx, Δy, δL), d/dt and d²/dt² at zero coordinate acceleration of a scalar function
/// of the local coordinates: dd = Σ_k ∂(d/dt)/∂c_k ċ_k, the Jet's rate gradient along ċ. What the
/// velocity-product term C q̇ needs (the bias accelerations), at about half a Jet's cost.
struct RateJet {
  double v{};
  Vector3 g{Vector3::Zero()};
  double d{};
  double dd{};
};

inline RateJet operator*(const RateJet& a, const RateJet& b) noexcept {
  return {a.v * b.v,
          a.v * b.g + b.v * a.g,
          a.v * b.d + b.v * a.d,
          a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd};
}
inline RateJet operator-(const RateJet& a) noexcept {
  return {-a.v, -a.g, -a.d, -a.dd};
}
inline RateJet operator+(double c, const RateJet& a) noexcept {
  return {c + a.v, a.g, a.d, a.dd};
}
inline RateJet timesCoordinate(const RateJet& a, double c, double cd, int k) noexcept {
  RateJet r{a.v * c, c * a.g, a.v * cd + c * a.d, a.dd * c + 2.0 * a.d * cd};
  r.g[k] += a.v;
  return r;
}

namespace detail {
// u = Δx² + Δy² and f(u) for f with value f0 and u-derivatives f1, f2, as jets.
inline Jet squaredBend(double x, double y, const Vector3& cd) noexcept {
  return {x * x + y * y,
          Vector3(2.0 * x, 2.0 * y, 0.0),
          2.0 * (x * cd[0] + y * cd[1]),
          Vector3(2.0 * cd[0], 2.0 * cd[1], 0.0)};
}
inline RateJet squaredBend(double x, double y, const Vector3& cd, RateJet /*tag*/) noexcept {
  return {x * x + y * y,
          Vector3(2.0 * x, 2.0 * y, 0.0),
          2.0 * (x * cd[0] + y * cd[1]),
          2.0 * (cd[0] * cd[0] + cd[1] * cd[1])};
}
inline Jet functionOf(const Jet& u, double f0, double f1, double f2) noexcept {
  return {f0, f1 * u.g, f1 * u.d, f2 * u.d * u.g + f1 * u.dg};
}
inline RateJet functionOf(const RateJet& u, double f0, double f1, double f2) noexcept {
  return {f0, f1 * u.g, f1 * u.d, f2 * u.d * u.d + f1 * u.dd};
}
}  // namespace detail

/// Cross-section directors R e_x, R e_y and translation t at one σ, as RateJets (dynamics, C q̇).
struct SegmentLocalRates {
  RateJet R[3][3];  ///< R[·][2] only with full_rotation
  RateJet t[3];
};

/// Local map of one segment: rotation and translation of the σ-frame relative to the base frame.
struct SegmentLocal {
  Jet R[3][3];  ///< rotation entries R(σ)_rc
  Jet t[3];     ///< translation entries t(σ)_r [m]

  [[nodiscard]] Matrix3 rotation() const noexcept {
    Matrix3 M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(r, c) = R[r][c].v;
    return M;
  }
  [[nodiscard]] Vector3 translation() const noexcept { return {t[0].v, t[1].v, t[2].v}; }
  /// ∂t/∂q_k (k = 0: Δx, 1: Δy, 2: δL); the rotation's parts: kinematics.cpp's veeOfProduct.
  [[nodiscard]] Vector3 translationGradient(int k) const noexcept {
    return {t[0].g[k], t[1].g[k], t[2].g[k]};
  }
  [[nodiscard]] Vector3 translationRate() const noexcept { return {t[0].d, t[1].d, t[2].d}; }
  [[nodiscard]] Vector3 translationRateGradient(int k) const noexcept {
    return {t[0].dg[k], t[1].dg[k], t[2].dg[k]};
  }
};

namespace detail {
template <class J, class Out>
inline void evaluateLocalMap(double rest_length,
                             double sigma,
                             const Vector3& c,
                             const Vector3& cd,
                             Out& out,
                             bool full_rotation) noexcept {
  const double x = c[0];
  const double y = c[1];
  const double len = rest_length + c[2];
  J u;
  if constexpr (std::is_same_v<J, Jet>) {
    u = squaredBend(x, y, cd);
  } else {
    u = squaredBend(x, y, cd, J{});
  }

  const double s2 = sigma * sigma;
  math::PccFunction fa;
  math::PccFunction fb;
  math::alphaBeta(s2 * u.v, fa, fb);
  // A(u) = σ²α(σ²u), B(u) = σβ(σ²u) and their u-derivatives.
  const J A = functionOf(u, s2 * fa.value, s2 * s2 * fa.d1, s2 * s2 * s2 * fa.d2);
  const J B = functionOf(u, sigma * fb.value, sigma * s2 * fb.d1, sigma * s2 * s2 * fb.d2);

  const J Ax = timesCoordinate(A, x, cd[0], 0);
  const J Ay = timesCoordinate(A, y, cd[1], 1);
  const J Axy = timesCoordinate(Ax, y, cd[1], 1);
  const J Bx = timesCoordinate(B, x, cd[0], 0);
  const J By = timesCoordinate(B, y, cd[1], 1);
  out.R[0][0] = 1.0 + (-timesCoordinate(Ax, x, cd[0], 0));
  out.R[0][1] = -Axy;
  out.R[1][0] = -Axy;
  out.R[1][1] = 1.0 + (-timesCoordinate(Ay, y, cd[1], 1));
  out.R[2][0] = -Bx;
  out.R[2][1] = -By;
  if (full_rotation) {
    out.R[0][2] = Bx;
    out.R[1][2] = By;
    out.R[2][2] = 1.0 + (-(A * u));
  }
  out.t[0] = timesCoordinate(Ax, len, cd[2], 2);
  out.t[1] = timesCoordinate(Ay, len, cd[2], 2);
  out.t[2] = timesCoordinate(B, len, cd[2], 2);
}
}  // namespace detail

/// Evaluates the local map at σ ∈ [0, 1] for local coordinates c = (Δx, Δy, δL) and rates cd.
/// With full_rotation == false the third column of R (R[·][2]) is left untouched: the dynamics'
/// quadrature needs only the cross-section directors R e_x, R e_y and t.
inline void evaluateSegmentLocal(double rest_length,
                                 double sigma,
                                 const Vector3& c,
                                 const Vector3& cd,
                                 SegmentLocal& out,
                                 bool full_rotation = true) noexcept {
  detail::evaluateLocalMap<Jet>(rest_length, sigma, c, cd, out, full_rotation);
}

/// The directors and translation with RateJets (the bias accelerations for C q̇); the whole
/// rotation with full_rotation.
inline void evaluateSegmentLocalRates(double rest_length,
                                      double sigma,
                                      const Vector3& c,
                                      const Vector3& cd,
                                      SegmentLocalRates& out,
                                      bool full_rotation = false) noexcept {
  detail::evaluateLocalMap<RateJet>(rest_length, sigma, c, cd, out, full_rotation);
}

}  // namespace softshape::kinematics
