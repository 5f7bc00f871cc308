#pragma once
// Test support: matrix comparison with a reason, finite differences, seeded randomness and an
// allocation counter (the "no heap allocation after setup" checks).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <gtest/gtest.h>
#include <random>
#include <sstream>

namespace softshape::testing {

/// |a - b|_max <= tol (absolute), with a readable report on failure.
template <class A, class B>
::testing::AssertionResult compareMatrices(const Eigen::MatrixBase<A>& a,
                                           const Eigen::MatrixBase<B>& b,
                                           double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size mismatch " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (!(err <= tol)) {
    std::ostringstream os;
    os << "max abs difference " << err << " > tol " << tol << "\nA =\n" << a << "\nB =\n" << b;
    return ::testing::AssertionFailure() << os.str();
  }
  return ::testing::AssertionSuccess();
}

/// Central finite-difference Jacobian of f: R^n -> R^m. Step h ~ eps^(1/3) gives error ~ eps^(2/3).
inline Eigen::MatrixXd finiteDifferenceJacobian(
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
    const Eigen::VectorXd& x,
    double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    Eigen::VectorXd xp = x;
    Eigen::VectorXd xm = x;
    xp[k] += h;
    xm[k] -= h;
    J.col(k) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Uniform vector in [lo, hi]^n from a seeded generator (no Eigen::Random in tests).
inline Eigen::VectorXd uniformVector(std::mt19937_64& rng, Eigen::Index n, double lo, double hi) {
  std::uniform_real_distribution<double> dist(lo, hi);
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = dist(rng);
  return v;
}

/// Number of global operator new calls so far in this process (all threads).
std::uint64_t allocationCount() noexcept;
/// Number of global operator new calls so far on the calling thread (other threads, e.g. device
/// emulators, are not counted). Eigen's malloc is not counted.
std::uint64_t threadAllocationCount() noexcept;

/// Counts allocations made while alive.
/// Counts operator new calls while alive. Eigen allocates with malloc, not operator new: where the
/// build defines EIGEN_RUNTIME_NO_MALLOC (dev and asan presets), the counter also forbids Eigen's
/// heap allocation, so an allocating Eigen expression in the measured code aborts the test.
class AllocationCounter {
 public:
  AllocationCounter() : start_(allocationCount()) {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
  }
  ~AllocationCounter() {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
  }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  [[nodiscard]] std::uint64_t count() const noexcept {
    return allocationCount() - start_;
  }

 private:
  std::uint64_t start_;
};

}  // namespace softshape::testing
