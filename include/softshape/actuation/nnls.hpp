#pragma once
// Lawson–Hanson non-negative least squares with a workspace sized at construction (no allocation
// per solve). Used by the general-layout tendon allocation (tendon_allocator.hpp).

#include <vector>

#include "softshape/core/types.hpp"

namespace softshape {

/// Solves min |E x − f|² subject to x ≥ 0 (Lawson & Hanson, "Solving Least Squares Problems",
/// ch. 23). The least-squares subproblems on the passive set use modified Gram–Schmidt with
/// re-orthogonalisation.
class NnlsSolver {
 public:
  NnlsSolver() = default;
  /// Workspace for problems up to max_rows × max_cols.
  NnlsSolver(int max_rows, int max_cols);

  /// Solves for E (rows × cols, within the capacity) and f (rows); writes x (cols).
  /// Returns the number of outer iterations, or −1 when the iteration limit (3·cols + 10) was hit
  /// (x is then the last feasible iterate, still ≥ 0). Never allocates.
  int solve(const Eigen::Ref<const MatrixX>& E,
            const Eigen::Ref<const VectorX>& f,
            VectorRef x) noexcept;

  [[nodiscard]] int maxRows() const noexcept { return static_cast<int>(Q_.rows()); }
  [[nodiscard]] int maxCols() const noexcept { return static_cast<int>(R_.rows()); }

 private:
  /// Least squares on the passive columns; false when a column is numerically dependent.
  bool solvePassive(const Eigen::Ref<const MatrixX>& E,
                    const Eigen::Ref<const VectorX>& f,
                    int p) noexcept;

  MatrixX Q_;  ///< orthonormal columns (max_rows × max_cols)
  MatrixX R_;  ///< upper triangle (max_cols × max_cols)
  VectorX w_, z_, y_, resid_, v_;
  std::vector<int> passive_list_;
  std::vector<char> is_passive_;
};

}  // namespace softshape
