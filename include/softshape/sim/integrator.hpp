#pragma once
// Integrators for the plant under a zero-order hold: advance(plant, x, t0, t1, input) integrates
// ẋ = f(x) with the input held over [t0, t1]. One integrator object per run; it keeps whatever it
// carries across holds (step size, Jacobian, solver memory).
//
//   kCvode         SUNDIALS CVODE BDF, dense direct solver, analytic Jacobian; re-initialised
//                  (CVodeReInit) at every hold. The accuracy reference.
//   kSdirk         (default) L-stable 3-stage order-3 SDIRK (Alexander), embedded order-2 error
//                  estimate filtered by (I − hγJ)⁻¹, step-size control inside the hold, last
//                  accepted step size carried across holds, simplified Newton with Jacobian reuse.
//   kRk4           fixed-step classical Runge–Kutta (explicit; needs dt ≲ 1e-4 s on the stiff
//   robots). kImplicitEuler fixed-step backward Euler (first order), Newton with Jacobian reuse.

#include <memory>
#include <string_view>

#include "softshape/core/types.hpp"
#include "softshape/sim/plant.hpp"

namespace softshape::sim {

enum class IntegratorKind { kCvode, kSdirk, kRk4, kImplicitEuler };

/// "cvode", "sdirk", "rk4", "implicit-euler".
[[nodiscard]] std::string_view integratorName(IntegratorKind kind) noexcept;

/// Integrator settings; each integrator reads the fields that apply to it.
struct IntegratorOptions {
  double rtol{1e-5};  ///< relative tolerance (cvode, sdirk) [-]
  double atol{1e-8};  ///< absolute tolerance on every state component (cvode, sdirk)
  double fixed_step{
      1e-4};  ///< largest step of the fixed-step methods [s]; the hold is split evenly
  double initial_step{1e-4};  ///< first step of sdirk [s]
  double max_step{0.0};       ///< upper bound on the step (sdirk, cvode); 0 = none [s]
  double newton_tolerance{1e-10};  ///< implicit Euler: Newton stop on ‖Δx‖_∞ relative to 1 + ‖x‖_∞
  /// sdirk: error test on q only (the first half of x); q̇'s local error inside a fast, strongly
  /// damped transient (a hold's input jump on δL) is not tested, q's is.
  bool position_error_only{true};
  int max_steps{500000};         ///< per advance() call
  int max_newton_iterations{7};  ///< per stage / step (sdirk, implicit Euler)
};

/// Work counters, cumulative since construction or reset().
struct IntegratorStats {
  long steps{0};              ///< accepted steps
  long rejected_steps{0};     ///< error-test and Newton-failure rejections
  long rhs_evals{0};          ///< f(x) evaluations (not counting those inside Jacobians)
  long jacobian_evals{0};     ///< ∂f/∂x evaluations
  long newton_iterations{0};  ///< nonlinear iterations
  long factorizations{0};     ///< LU factorisations of the iteration matrix (sdirk, implicit Euler)
};

/// Outcome of one advance() call.
enum class [[nodiscard]] AdvanceStatus{
    kOk,
    kTooManySteps,   ///< max_steps reached before t1
    kStepTooSmall,   ///< error control or Newton drove the step below the round-off limit
    kNonFinite,      ///< NaN/Inf in the state (e.g. RK4 beyond its stability limit)
    kSolverFailure,  ///< CVODE returned an error flag
};

/// One-step integration of a held-input interval.
class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Integrates x from t0 to t1 (> t0) with `input` held; x is updated in place.
  virtual AdvanceStatus advance(
      Plant& plant, VectorRef x, double t0, double t1, const Input& input) = 0;
  /// Forgets carried state (step size, Jacobian, solver memory) and zeroes the statistics.
  virtual void reset() = 0;
  [[nodiscard]] virtual IntegratorKind kind() const noexcept = 0;
  [[nodiscard]] const IntegratorStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const IntegratorOptions& options() const noexcept { return options_; }

 protected:
  explicit Integrator(IntegratorOptions options) : options_(options) {}
  IntegratorOptions options_;
  IntegratorStats stats_;
};

/// Creates an integrator of the given kind for states of size `state_size` (= plant.stateSize()).
[[nodiscard]] std::unique_ptr<Integrator> makeIntegrator(IntegratorKind kind,
                                                         int state_size,
                                                         IntegratorOptions options = {});

}  // namespace softshape::sim
