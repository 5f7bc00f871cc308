#pragma once
// Static equilibria and the underactuated reference (docs/model.md §6).

#include <string>
#include <vector>

#include "softshape/core/types.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

enum class SolveStatus {
  kConverged,         ///< residual below tolerance
  kMaxIterations,     ///< no convergence within the iteration budget
  kSingular,          ///< the Jacobian became singular / ill-conditioned
  kOutsideWorkspace,  ///< converged, but outside model.limits
  kInfeasible,        ///< no equilibrium reaches the target (residual stalls above tolerance)
};
const char* toString(SolveStatus status) noexcept;

struct EquilibriumOptions {
  int max_iterations{100};
  double tolerance{1e-10};  ///< on the residual norm [N·m or N]
  double max_step{0.3};     ///< largest Newton step norm in q [rad / m]
};

struct EquilibriumResult {
  SolveStatus status{SolveStatus::kMaxIterations};
  VectorX q;          ///< the configuration found (nq)
  double residual{};  ///< |G(q) + K q − τ|
  int iterations{};
  std::string message;  ///< human-readable outcome
};

/// Solves G(q) + K q = τ (τ over all nq coordinates) by damped Newton from q0, with the exact
/// Jacobian ∂(G + K q)/∂q (inverseDynamicsDerivatives at rest).
EquilibriumResult solveEquilibrium(const Model& model,
                                   Data& data,
                                   const ConstVectorRef& tau,
                                   const ConstVectorRef& q0,
                                   const EquilibriumOptions& options = {});

struct ReferenceResult {
  SolveStatus status{SolveStatus::kMaxIterations};
  VectorX q_bar;       ///< full reference configuration (nq): q̄_a solved, q̄_u as requested
  VectorX q_bar_a;     ///< actuated part (model.numActuated()), ordered as model.actuated_indices
  VectorX tau_bar_a;   ///< steady actuation τ̄ = G_a(q̄) + K_aa q̄_a (numActuated)
  double residual{};   ///< |G_u(q̄) + K_uu q̄_u|
  double condition{};  ///< condition number of ∂G_u/∂q̄_a(free) at the solution
  int iterations{};
  std::string message;
};

/// For a desired passive shape q̄_u (numUnactuated, ordered as model.unactuated_indices) finds the
/// actuated reference q̄_a with G_u(q̄_a, q̄_u) + K_uu q̄_u = 0. The free unknowns are the actuated
/// coordinates not listed in `fixed_actuated` (by q index; by default every δL of an actuated
/// segment), which keep their value from `q_a_guess`. Damped Gauss–Newton, warm-started from the
/// guess. For a fully actuated model it returns q̄ = (q_a_guess) with τ̄ = G_a + K_aa q̄_a.
ReferenceResult solveUnderactuatedReference(const Model& model,
                                            Data& data,
                                            const ConstVectorRef& q_u_target,
                                            const ConstVectorRef& q_a_guess,
                                            const EquilibriumOptions& options = {},
                                            const std::vector<int>* fixed_actuated = nullptr);

}  // namespace softshape
