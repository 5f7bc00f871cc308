#include "softshape/math/small_dense.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <gtest/gtest.h>
#include <limits>
#include <random>
#include <vector>

#include "softshape/core/types.hpp"

namespace softshape::math {
namespace {

MatrixX randomMatrix(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixX a(n, n);
  for (Index c = 0; c < n; ++c)
    for (Index r = 0; r < n; ++r) a(r, c) = u(rng);
  return a;
}

VectorX randomVector(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VectorX b(n);
  for (Index r = 0; r < n; ++r) b[r] = u(rng);
  return b;
}

// Mass-matrix-like SPD matrices (entries spanning several decades, as M of a soft robot with
// bending and elongation coordinates) against Eigen's LLT: the factor and the solve.
TEST(SmallDense, CholeskyMatchesEigenLltOnRandomSpdMatrices) {
  std::mt19937_64 rng(11);
  for (int n : {1, 2, 3, 5, 6, 9, 17, 40}) {
    for (int trial = 0; trial < 20; ++trial) {
      const MatrixX b = randomMatrix(rng, n);
      VectorX scale(n);
      for (Index i = 0; i < n; ++i) scale[i] = std::pow(10.0, -3.0 * static_cast<double>(i % 3));
      const MatrixX a = scale.asDiagonal() * (b * b.transpose() + 0.1 * MatrixX::Identity(n, n)) *
                        scale.asDiagonal();
      MatrixX l = a;
      l.triangularView<Eigen::StrictlyUpper>().setConstant(
          std::numeric_limits<double>::quiet_NaN());
      ASSERT_TRUE(choleskyInPlace(l.data(), n));  // the strict upper triangle is never read
      const Eigen::LLT<MatrixX> ref(a);
      const MatrixX l_ref = ref.matrixL();
      const MatrixX lower = l.triangularView<Eigen::Lower>();
      EXPECT_LE((lower - l_ref).norm(), 1e-12 * l_ref.norm()) << "n = " << n;
      EXPECT_LE((lower * lower.transpose() - a).norm(), 1e-13 * a.norm()) << "n = " << n;

      const VectorX rhs = randomVector(rng, n);
      VectorX x = rhs;
      choleskySolveInPlace(l.data(), n, x.data());
      const VectorX x_ref = ref.solve(rhs);
      // backward stable: residual at rounding level relative to |A| |x|
      EXPECT_LE((a * x - rhs).norm(), 1e-14 * n * (a.norm() * x.norm() + rhs.norm()))
          << "n = " << n;
      EXPECT_LE((x - x_ref).norm(), 1e-9 * x_ref.norm()) << "n = " << n;
    }
  }
}

TEST(SmallDense, CholeskyReportsMatricesThatAreNotPositiveDefinite) {
  MatrixX indefinite(2, 2);
  indefinite << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and −1
  EXPECT_FALSE(choleskyInPlace(indefinite.data(), 2));
  MatrixX semidefinite = MatrixX::Ones(3, 3);  // rank 1
  EXPECT_FALSE(choleskyInPlace(semidefinite.data(), 3));
  MatrixX corrupt = MatrixX::Identity(3, 3);
  corrupt(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(choleskyInPlace(corrupt.data(), 3));
  MatrixX ok = MatrixX::Identity(3, 3);
  EXPECT_TRUE(choleskyInPlace(ok.data(), 3));
}

// General matrices, including ones that need row interchanges (a zero leading entry) and the
// Rosenbrock iteration matrices I − hγJ of a stiff 2nq system, against Eigen's PartialPivLU.
TEST(SmallDense, LuMatchesEigenPartialPivLu) {
  std::mt19937_64 rng(12);
  for (int n : {1, 2, 4, 10, 12, 33}) {
    for (int trial = 0; trial < 20; ++trial) {
      MatrixX a = randomMatrix(rng, n);
      if (trial % 4 == 1 && n > 1) a(0, 0) = 0.0;  // pivoting is required
      if (trial % 4 == 2 && n % 2 == 0) {          // W = I − hγJ, J = [[0, I], [A, B]] stiff
        const int nq = n / 2;
        MatrixX j = MatrixX::Zero(n, n);
        j.topRightCorner(nq, nq).setIdentity();
        j.bottomLeftCorner(nq, nq) = -1e4 * randomMatrix(rng, nq).cwiseAbs();
        j.bottomRightCorner(nq, nq) = -1e2 * MatrixX::Identity(nq, nq) + randomMatrix(rng, nq);
        a = MatrixX::Identity(n, n) - 0.01 * 0.4358665215 * j;
      }
      MatrixX lu = a;
      std::vector<int> piv(static_cast<std::size_t>(n));
      ASSERT_TRUE(luInPlace(lu.data(), n, piv.data()));
      const Eigen::PartialPivLU<MatrixX> ref(a);
      EXPECT_LE((lu - ref.matrixLU()).norm(), 1e-12 * ref.matrixLU().norm()) << "n = " << n;

      const VectorX rhs = randomVector(rng, n);
      VectorX x = rhs;
      luSolveInPlace(lu.data(), piv.data(), n, x.data());
      const VectorX x_ref = ref.solve(rhs);
      EXPECT_LE((x - x_ref).norm(), 1e-10 * (1.0 + x_ref.norm())) << "n = " << n;
      EXPECT_LE((a * x - rhs).norm(), 1e-11 * (a.norm() * x.norm() + rhs.norm())) << "n = " << n;
    }
  }
}

TEST(SmallDense, LuReportsSingularAndCorruptMatrices) {
  MatrixX singular(3, 3);
  singular << 1, 2, 3, 2, 4, 6, 0, 1, 1;  // row 2 = 2 · row 1
  std::vector<int> piv(3);
  EXPECT_FALSE(luInPlace(singular.data(), 3, piv.data()));
  MatrixX corrupt = MatrixX::Identity(3, 3);
  corrupt(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(luInPlace(corrupt.data(), 3, piv.data()));
}

}  // namespace
}  // namespace softshape::math
