#pragma once
// Forward-mode dual numbers with W tangent directions: x = v + Σ_k e_k ε_k, ε_j ε_k = 0. Every
// operation carries the exact first derivatives of its result along the W seeded directions, so a
// function written for a generic scalar and evaluated on Dual<W> returns its value and W
// directional derivatives to rounding (the dynamics derivatives, docs/model.md §5). The tangent
// loops are over a fixed W and vectorise.

#include <cmath>
#include <complex>

namespace softshape::math {

template <int W>
struct Dual {
  static_assert(W >= 1);
  // Not zero-initialised by default: every operation assigns all entries (a default-constructed
  // Dual is as indeterminate as a default-constructed double).
  double v;                            ///< value
  double e[static_cast<unsigned>(W)];  ///< tangents ∂v/∂(seed k)

  Dual() = default;
  // NOLINTNEXTLINE(google-explicit-constructor): constants promote implicitly, as for double
  Dual(double value) noexcept : v(value) {
    for (int k = 0; k < W; ++k) e[k] = 0.0;
  }

  /// value with tangent 1 along seed k
  static Dual seeded(double value, int k) noexcept {
    Dual r(value);
    r.e[k] = 1.0;
    return r;
  }

  Dual& operator+=(const Dual& b) noexcept {
    v += b.v;
    for (int k = 0; k < W; ++k) e[k] += b.e[k];
    return *this;
  }
  Dual& operator-=(const Dual& b) noexcept {
    v -= b.v;
    for (int k = 0; k < W; ++k) e[k] -= b.e[k];
    return *this;
  }
};

template <int W>
inline Dual<W> operator+(Dual<W> a, const Dual<W>& b) noexcept {
  return a += b;
}
template <int W>
inline Dual<W> operator-(Dual<W> a, const Dual<W>& b) noexcept {
  return a -= b;
}
template <int W>
inline Dual<W> operator*(const Dual<W>& a, const Dual<W>& b) noexcept {
  Dual<W> r;
  r.v = a.v * b.v;
  for (int k = 0; k < W; ++k) r.e[k] = a.v * b.e[k] + b.v * a.e[k];
  return r;
}
template <int W>
inline Dual<W> operator-(const Dual<W>& a) noexcept {
  Dual<W> r;
  r.v = -a.v;
  for (int k = 0; k < W; ++k) r.e[k] = -a.e[k];
  return r;
}
template <int W>
inline Dual<W> operator*(double s, const Dual<W>& a) noexcept {
  Dual<W> r;
  r.v = s * a.v;
  for (int k = 0; k < W; ++k) r.e[k] = s * a.e[k];
  return r;
}
template <int W>
inline Dual<W> operator*(const Dual<W>& a, double s) noexcept {
  return s * a;
}
template <int W>
inline Dual<W> operator+(double c, Dual<W> a) noexcept {
  a.v += c;
  return a;
}
template <int W>
inline Dual<W> operator+(Dual<W> a, double c) noexcept {
  a.v += c;
  return a;
}
template <int W>
inline Dual<W> operator-(double c, const Dual<W>& a) noexcept {
  Dual<W> r;
  r.v = c - a.v;
  for (int k = 0; k < W; ++k) r.e[k] = -a.e[k];
  return r;
}
template <int W>
inline Dual<W> operator-(Dual<W> a, double c) noexcept {
  a.v -= c;
  return a;
}
template <int W>
inline Dual<W> operator/(const Dual<W>& a, const Dual<W>& b) noexcept {
  // (a/b)' = (a' b − a b')/b² = (a' − (a/b) b')/b
  Dual<W> r;
  const double inv = 1.0 / b.v;
  r.v = a.v * inv;
  for (int k = 0; k < W; ++k) r.e[k] = (a.e[k] - r.v * b.e[k]) * inv;
  return r;
}
template <int W>
inline Dual<W> operator/(const Dual<W>& a, double s) noexcept {
  return (1.0 / s) * a;
}
template <int W>
inline Dual<W> operator/(double c, const Dual<W>& b) noexcept {
  return Dual<W>(c) / b;
}

/// f(a) with f(a.v) = value and f'(a.v) = slope: the chain rule on every tangent.
template <int W>
inline Dual<W> chain(const Dual<W>& a, double value, double slope) noexcept {
  Dual<W> r;
  r.v = value;
  for (int k = 0; k < W; ++k) r.e[k] = slope * a.e[k];
  return r;
}
template <int W>
inline Dual<W> sqrt(const Dual<W>& a) noexcept {
  const double s = std::sqrt(a.v);
  return chain(a, s, 0.5 / s);
}
template <int W>
inline Dual<W> sin(const Dual<W>& a) noexcept {
  return chain(a, std::sin(a.v), std::cos(a.v));
}
template <int W>
inline Dual<W> cos(const Dual<W>& a) noexcept {
  return chain(a, std::cos(a.v), -std::sin(a.v));
}

/// The real value of a generic scalar, for branches that must not depend on the tangents.
inline double realValue(double x) noexcept {
  return x;
}
inline double realValue(const std::complex<double>& x) noexcept {
  return x.real();
}
template <int W>
inline double realValue(const Dual<W>& x) noexcept {
  return x.v;
}

}  // namespace softshape::math
