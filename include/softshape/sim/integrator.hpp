#pragma once
// Integrators for the plant under a zero-order hold: advance(plant, x, t0, t1, input) integrates
// ẋ = f(x) with the input held over [t0, t1]. One integrator object per run; it keeps whatever it
// carries across holds (step size, Jacobian, solver memory).
//
//   kRosenbrock     (default) linearly implicit Rosenbrock-W method ROS34PW2 (Rang & Angermann
//                   2005): 4 stages, order 3 for any approximate Jacobian, L-stable, stiffly
//                   accurate; embedded order-2 error estimate on q, step-size control inside the
//                   hold, the hold covered by equal steps (one step per hold once h ≳ the hold),
//                   step size, Jacobian and LU of I − hγJ carried across holds (the Jacobian is
//                   re-evaluated only after repeated rejections). No Newton iteration.
//   kRosenbrock2    ROS2 (Verwer et al. 1999) in the same driver: 2 stages, order 2 for any
//                   approximate Jacobian, L-stable; embedded order-1 estimate. Two right-hand sides
//                   a step: the fastest at loose tolerances (docs/performance.md).
//   kCvode          SUNDIALS CVODE BDF, dense direct solver, analytic Jacobian; re-initialised
//                   (CVodeReInit) at every hold. The accuracy reference.
//   kSdirk          L-stable 3-stage order-3 SDIRK (Alexander), embedded order-2 error estimate
//                   filtered by (I − hγJ)⁻¹, step-size control inside the hold, last accepted step
//                   size carried across holds, simplified Newton with Jacobian reuse.
//   kRk4            fixed-step classical Runge–Kutta (explicit; needs dt ≲ 1e-4 s on the stiff
//                   robots).
//   kImplicitEuler  fixed-step backward Euler (first order), Newton with Jacobian reuse.

#include <functional>
#include <memory>
#include <optional>
#include <string_view>

#include "softshape/core/types.hpp"
#include "softshape/sim/plant.hpp"

namespace softshape::sim {

enum class IntegratorKind { kCvode, kSdirk, kRk4, kImplicitEuler, kRosenbrock, kRosenbrock2 };

/// The integrator used when none is chosen (CLI, experiment specs, twin, tuner).
inline constexpr IntegratorKind kDefaultIntegrator = IntegratorKind::kRosenbrock;

/// "cvode", "sdirk", "rk4", "implicit-euler", "rosenbrock", "rosenbrock2".
[[nodiscard]] std::string_view integratorName(IntegratorKind kind) noexcept;
/// The kind named by integratorName(kind); nullopt for any other name.
[[nodiscard]] std::optional<IntegratorKind> integratorFromName(std::string_view name) noexcept;
/// The accepted names for messages: "rosenbrock (default), rosenbrock2, sdirk, cvode, rk4,
/// implicit-euler".
[[nodiscard]] std::string_view integratorNameList() noexcept;

/// Integrator settings; each integrator reads the fields that apply to it.
struct IntegratorOptions {
  double rtol{1e-5};  ///< relative tolerance (cvode, sdirk, rosenbrock) [-]
  double atol{1e-8};  ///< absolute tolerance on every state component (cvode, sdirk, rosenbrock)
  double fixed_step{
      1e-4};  ///< largest step of the fixed-step methods [s]; the hold is split evenly
  double initial_step{1e-4};  ///< first step of sdirk, rosenbrock [s]
  double max_step{0.0};       ///< upper bound on the step (sdirk, rosenbrock, cvode); 0 = none [s]
  double newton_tolerance{1e-10};  ///< implicit Euler: Newton stop on ‖Δx‖_∞ relative to 1 + ‖x‖_∞
  /// sdirk, rosenbrock: error test on q only (the first half of x); q̇'s local error inside a fast,
  /// strongly damped transient (a hold's input jump on δL) is not tested, q's is.
  bool position_error_only{true};
  /// rosenbrock: error-controlled steps (true), or fixed steps of at most fixed_step with the hold
  /// split evenly and no error test (false; convergence-order checks).
  bool adaptive{true};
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
  long factorizations{0};     ///< LU factorisations of the iteration matrix (sdirk, rosenbrock,
                              ///< implicit Euler)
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

/// Applied to every Jacobian the Rosenbrock-W integrator evaluates, before it is used.
using JacobianTransform = std::function<void(MatrixX& jacobian)>;
/// A Rosenbrock-W integrator (kRosenbrock or kRosenbrock2) using transform(∂f/∂x) as its
/// Jacobian: the methods keep their order for any approximate Jacobian (tests check this with
/// perturbed Jacobians).
[[nodiscard]] std::unique_ptr<Integrator> makeRosenbrockIntegrator(
    int state_size,
    IntegratorOptions options,
    JacobianTransform transform,
    IntegratorKind kind = IntegratorKind::kRosenbrock);

}  // namespace softshape::sim
