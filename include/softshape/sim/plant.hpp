#pragma once
// The simulated plant: continuous robot dynamics driven by held tendon tensions (or motor currents)
// and an optional generalised force, with a simple motor model (current quantisation and limit,
// torque constant, spool radius, speed limit as a bound on tendon retraction speed).
// Sensor models live in sensors.hpp and are kept apart from the physics.
//
// State x = (q, q̇) of size 2·nq. ẋ = (q̇, q̈(q, q̇, τ)), τ = J_T F_eff + τ_ext.

#include <vector>

#include "softshape/core/types.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape::sim {

/// Plant state x = (q, q̇): first nq entries q [rad, m], then q̇ [rad/s, m/s].
using State = VectorX;

/// How the tendon tensions are commanded in an Input.
enum class TensionCommand {
  kTension,  ///< Input::tension is the tension [N] per tendon
  kCurrent,  ///< Input::current_a is the motor current [A] per tendon (through the motor model)
};

/// Input held over one control interval (zero-order hold).
struct Input {
  TensionCommand mode{TensionCommand::kTension};
  VectorX tension;  ///< commanded tension per tendon [N]; negatives are clamped to 0 (tendons pull)
  VectorX current_a;  ///< commanded motor current per tendon [A] (mode kCurrent)
  VectorX tau;        ///< external generalised force over q (nq) [N·m, N]; empty = none

  /// Zero input sized for a plant with `num_tendons` tendons and `nq` coordinates.
  static Input zero(int num_tendons, int nq);
};

/// Motor parameters used by the plant for one tendon.
struct MotorParams {
  double spool_radius{0.01};     ///< [m]
  double torque_constant{2.6};   ///< output torque per current [N·m/A]
  double current_unit{2.69e-3};  ///< quantum of the current command [A per LSB]
  int current_limit_lsb{648};    ///< |current| limit [LSB]
  double speed_limit{3.1};       ///< output shaft speed limit [rad/s]
};

/// Plant options.
struct PlantOptions {
  /// Motor per tendon; empty = taken from model.description.motors through each tendon's `motor`
  /// index, and MotorParams{} defaults where a tendon has no motor.
  std::vector<MotorParams> motors;
  /// Apply the motor speed limit: when tendon j retracts at speed s_j = J_T(:,j)ᵀ q̇ faster than
  /// s_max = spool_radius · speed_limit, its tension is scaled by max(0, 1 − (s_j −
  /// s_max)/(w·s_max)) with w = speed_limit_band (a continuous ramp: the motor cannot keep pulling
  /// faster than it turns). The integrators' Jacobians ignore this factor (it only affects Newton
  /// convergence).
  bool speed_limit{false};
  double speed_limit_band{0.1};  ///< relative width w of the ramp [-]
};

/// Tension [N] produced by a commanded current [A]: quantised to the current unit (round to
/// nearest LSB), clamped to ±limit, times the torque constant, divided by the spool radius, and
/// clamped to ≥ 0 (a negative current unwinds: the tendon goes slack).
[[nodiscard]] double tensionFromCurrent(const MotorParams& motor, double current_a) noexcept;
/// Commanded current [A] → current command in LSB (rounded, clamped to ±limit).
[[nodiscard]] int currentToLsb(const MotorParams& motor, double current_a) noexcept;

/// Continuous dynamics of one robot with its motors. Owns its Data; not thread-safe.
class Plant {
 public:
  /// `model` must outlive the plant.
  explicit Plant(const Model& model, PlantOptions options = {});

  [[nodiscard]] const Model& model() const noexcept { return *model_; }
  [[nodiscard]] int nq() const noexcept { return nq_; }
  [[nodiscard]] int stateSize() const noexcept { return 2 * nq_; }
  [[nodiscard]] int numTendons() const noexcept { return num_tendons_; }
  [[nodiscard]] const std::vector<MotorParams>& motors() const noexcept { return motors_; }
  [[nodiscard]] const PlantOptions& options() const noexcept { return options_; }

  /// Holds `u`: converts currents to tensions, clamps tensions to ≥ 0, stores τ_ext.
  /// Sizes must match (tension/current: numTendons() or empty = 0; tau: nq or empty). No
  /// allocation.
  void setInput(const Input& u) noexcept;
  /// Held tensions after current conversion and clamping, before the speed limit [N].
  [[nodiscard]] const VectorX& heldTension() const noexcept { return held_tension_; }
  /// Tensions actually applied at the last rhs() call (after the speed limit) [N].
  [[nodiscard]] const VectorX& appliedTension() const noexcept { return applied_tension_; }

  /// Generalised force τ = J_T F_eff(q̇) + τ_ext at state x; result in an internal buffer.
  const VectorX& generalizedForce(const ConstVectorRef& x) noexcept;
  /// ẋ = f(x) with the held input. No allocation.
  void rhs(const ConstVectorRef& x, VectorRef xdot) noexcept;
  /// ∂f/∂x (2nq × 2nq) = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]] at x with τ frozen at its value at x
  /// (uses forwardDynamicsJacobians; allocates).
  void jacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> jac);
  /// The block ∂q̈/∂q̇ = −M⁻¹(2C + D) of ∂f/∂x alone (nq × nq), exact and cheap (one evaluation of
  /// the C matrix); τ's dependence on q̇ through the motor speed limit is not included, as in
  /// jacobian(). No allocation.
  void velocityJacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> block) noexcept;
  /// Total mechanical energy T + U_g + U_e [J] at x.
  [[nodiscard]] double energy(const ConstVectorRef& x) noexcept;

  /// Number of rhs() and jacobian() calls since construction.
  [[nodiscard]] long rhsCount() const noexcept { return rhs_count_; }
  [[nodiscard]] long jacobianCount() const noexcept { return jacobian_count_; }

 private:
  const Model* model_;
  PlantOptions options_;
  Data data_;
  int nq_;
  int num_tendons_;
  std::vector<MotorParams> motors_;
  VectorX held_tension_;
  VectorX applied_tension_;
  VectorX tau_ext_;
  VectorX tau_;
  MatrixX dqdd_dq_;
  MatrixX dqdd_dv_;
  long rhs_count_{0};
  long jacobian_count_{0};
};

}  // namespace softshape::sim
