#pragma once
// Dense factorisations of the small matrices of the hot path (the mass matrix, nq × nq, and the
// Rosenbrock iteration matrix, 2nq × 2nq; nq ≲ 60): plain loops, no allocation. At these sizes the
// blocking and dispatch of Eigen's general-size LLT and PartialPivLU cost more than the arithmetic
// (docs/performance.md: in earlier builds about a sixth of a simulated hold went to them). Storage
// is column-major with leading dimension n, as Eigen's MatrixX; tests/math/small_dense_test.cpp
// checks every routine against Eigen's.

#include <cmath>
#include <utility>

namespace softshape::math {

/// A = L Lᵀ in place for a symmetric positive-definite A (n × n): the lower triangle of `a`
/// becomes L; the strict upper triangle is neither read nor written. False (and `a` partly
/// overwritten) when A is not numerically positive definite.
inline bool choleskyInPlace(double* a, int n) noexcept {
  for (int j = 0; j < n; ++j) {
    double* col_j = a + static_cast<long>(j) * n;
    const double d = col_j[j];
    if (!(d > 0.0)) return false;  // also NaN
    const double l_jj = std::sqrt(d);
    col_j[j] = l_jj;
    const double inv = 1.0 / l_jj;
    for (int i = j + 1; i < n; ++i) col_j[i] *= inv;
    // right-looking update of the trailing lower triangle: A(i, c) −= L(i, j) L(c, j)
    for (int c = j + 1; c < n; ++c) {
      double* col_c = a + static_cast<long>(c) * n;
      const double l_cj = col_j[c];
      for (int i = c; i < n; ++i) col_c[i] -= col_j[i] * l_cj;
    }
  }
  return true;
}

/// Solves L Lᵀ x = b in place (b ← x) with the factor of choleskyInPlace.
inline void choleskySolveInPlace(const double* l, int n, double* b) noexcept {
  for (int j = 0; j < n; ++j) {  // L y = b
    const double* col_j = l + static_cast<long>(j) * n;
    b[j] /= col_j[j];
    for (int i = j + 1; i < n; ++i) b[i] -= col_j[i] * b[j];
  }
  for (int j = n - 1; j >= 0; --j) {  // Lᵀ x = y
    const double* col_j = l + static_cast<long>(j) * n;
    double s = b[j];
    for (int i = j + 1; i < n; ++i) s -= col_j[i] * b[i];
    b[j] = s / col_j[j];
  }
}

/// P A = L U in place with partial (row) pivoting, as LAPACK's getrf: `a` becomes U (upper
/// triangle) and the unit-lower L (strict lower triangle); row j was swapped with row piv[j] at
/// step j. False when a pivot is exactly zero or not finite (singular or corrupt A).
inline bool luInPlace(double* a, int n, int* piv) noexcept {
  for (int j = 0; j < n; ++j) {
    double* col_j = a + static_cast<long>(j) * n;
    int p = j;
    double best = std::abs(col_j[j]);
    for (int i = j + 1; i < n; ++i) {
      const double v = std::abs(col_j[i]);
      if (v > best) {
        best = v;
        p = i;
      }
    }
    piv[j] = p;
    if (!(best > 0.0) || !std::isfinite(best)) return false;
    if (p != j) {
      for (int c = 0; c < n; ++c)
        std::swap(a[static_cast<long>(c) * n + j], a[static_cast<long>(c) * n + p]);
    }
    const double inv = 1.0 / col_j[j];
    for (int i = j + 1; i < n; ++i) col_j[i] *= inv;
    for (int c = j + 1; c < n; ++c) {
      double* col_c = a + static_cast<long>(c) * n;
      const double u_jc = col_c[j];
      if (u_jc == 0.0) continue;
      for (int i = j + 1; i < n; ++i) col_c[i] -= col_j[i] * u_jc;
    }
  }
  return true;
}

/// Solves A x = b in place (b ← x) with the factors of luInPlace.
inline void luSolveInPlace(const double* lu, const int* piv, int n, double* b) noexcept {
  for (int j = 0; j < n; ++j) {
    if (piv[j] != j) std::swap(b[j], b[piv[j]]);
  }
  for (int j = 0; j < n; ++j) {  // unit-lower L
    const double* col_j = lu + static_cast<long>(j) * n;
    const double bj = b[j];
    for (int i = j + 1; i < n; ++i) b[i] -= col_j[i] * bj;
  }
  for (int j = n - 1; j >= 0; --j) {  // U
    const double* col_j = lu + static_cast<long>(j) * n;
    b[j] /= col_j[j];
    const double bj = b[j];
    for (int i = 0; i < j; ++i) b[i] -= col_j[i] * bj;
  }
}

}  // namespace softshape::math
