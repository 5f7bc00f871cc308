#include "softshape/actuation/nnls.hpp"

#include <cmath>
#include <limits>

#include "softshape/core/assert.hpp"

namespace softshape {

NnlsSolver::NnlsSolver(int max_rows, int max_cols)
    : Q_(MatrixX::Zero(max_rows, max_cols)),
      R_(MatrixX::Zero(max_cols, max_cols)),
      w_(VectorX::Zero(max_cols)),
      z_(VectorX::Zero(max_cols)),
      y_(VectorX::Zero(max_cols)),
      resid_(VectorX::Zero(max_rows)),
      v_(VectorX::Zero(max_rows)),
      passive_list_(static_cast<std::size_t>(max_cols), 0),
      is_passive_(static_cast<std::size_t>(max_cols), 0) {
  SOFTSHAPE_DEMAND(max_rows > 0 && max_cols > 0);
}

bool NnlsSolver::solvePassive(const Eigen::Ref<const MatrixX>& E,
                              const Eigen::Ref<const VectorX>& f,
                              int p) noexcept {
  const Index rows = E.rows();
  for (int k = 0; k < p; ++k) {
    const Index col = passive_list_[static_cast<std::size_t>(k)];
    v_.head(rows) = E.col(col);
    const double norm0 = v_.head(rows).norm();
    for (int j = 0; j < k; ++j) R_(j, k) = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      for (int j = 0; j < k; ++j) {
        const double r = Q_.col(j).head(rows).dot(v_.head(rows));
        R_(j, k) += r;
        v_.head(rows) -= r * Q_.col(j).head(rows);
      }
    }
    const double rkk = v_.head(rows).norm();
    if (!(rkk > 1e-12 * norm0) || !(norm0 > 0.0)) return false;
    R_(k, k) = rkk;
    Q_.col(k).head(rows) = v_.head(rows) / rkk;
  }
  for (int k = 0; k < p; ++k) y_[k] = Q_.col(k).head(rows).dot(f);
  for (int k = p - 1; k >= 0; --k) {
    double s = y_[k];
    for (int j = k + 1; j < p; ++j) s -= R_(k, j) * z_[j];
    z_[k] = s / R_(k, k);
  }
  return true;
}

int NnlsSolver::solve(const Eigen::Ref<const MatrixX>& E,
                      const Eigen::Ref<const VectorX>& f,
                      VectorRef x) noexcept {
  const Index rows = E.rows();
  const Index cols = E.cols();
  SOFTSHAPE_ASSERT(rows <= Q_.rows() && cols <= R_.rows());
  SOFTSHAPE_ASSERT(f.size() == rows && x.size() == cols);
  x.setZero();
  for (Index j = 0; j < cols; ++j) is_passive_[static_cast<std::size_t>(j)] = 0;
  int p = 0;
  const double scale =
      std::max(1.0, E.cwiseAbs().maxCoeff() * std::max(1.0, f.cwiseAbs().maxCoeff()));
  const double tol = 1e-13 * scale * static_cast<double>(cols);
  const int max_iterations = 3 * static_cast<int>(cols) + 10;
  int iteration = 0;
  while (true) {
    resid_.head(rows) = f;
    resid_.head(rows).noalias() -= E * x;
    // w = Eᵀ (f − E x), the negative gradient.
    int t = -1;
    double w_max = tol;
    for (Index j = 0; j < cols; ++j) {
      if (is_passive_[static_cast<std::size_t>(j)]) continue;
      const double wj = E.col(j).dot(resid_.head(rows));
      if (wj > w_max) {
        w_max = wj;
        t = static_cast<int>(j);
      }
    }
    if (t < 0 || p >= rows) return iteration;
    if (++iteration > max_iterations) return -1;
    passive_list_[static_cast<std::size_t>(p)] = t;
    is_passive_[static_cast<std::size_t>(t)] = 1;
    ++p;
    int inner = 0;
    while (true) {
      if (!solvePassive(E, f, p)) {
        // The entering column is dependent on the passive set: stop at the current iterate.
        is_passive_[static_cast<std::size_t>(t)] = 0;
        --p;
        return iteration;
      }
      bool all_positive = true;
      for (int k = 0; k < p; ++k) all_positive = all_positive && z_[k] > 0.0;
      if (all_positive) {
        for (int k = 0; k < p; ++k) x[passive_list_[static_cast<std::size_t>(k)]] = z_[k];
        break;
      }
      // Step toward z until the first passive variable hits zero.
      double alpha = std::numeric_limits<double>::infinity();
      for (int k = 0; k < p; ++k) {
        if (z_[k] <= 0.0) {
          const double xk = x[passive_list_[static_cast<std::size_t>(k)]];
          alpha = std::min(alpha, xk / (xk - z_[k]));
        }
      }
      int kept = 0;
      for (int k = 0; k < p; ++k) {
        const int j = passive_list_[static_cast<std::size_t>(k)];
        x[j] += alpha * (z_[k] - x[j]);
        if (x[j] <= 1e-15 * scale || (z_[k] <= 0.0 && x[j] <= 0.0)) {
          x[j] = 0.0;
          is_passive_[static_cast<std::size_t>(j)] = 0;
        } else {
          passive_list_[static_cast<std::size_t>(kept++)] = j;
        }
      }
      p = kept;
      if (++inner > max_iterations) return -1;
      if (p == 0) break;
    }
  }
}

}  // namespace softshape
