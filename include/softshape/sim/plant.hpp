#pragma once
// The simulated plant: continuous robot dynamics driven by held tendon tensions (or motor currents)
// and an optional generalised force. Currents become tensions through the one motor model
// (actuation/motor_current.hpp: quantisation, limit, direction, torque constant, spool radius);
// the motor's stall torque caps the tensions and its torque–speed line bounds them while the
// tendon retracts (PlantOptions, docs/actuators.md).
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
  /// Input::current_a is the device current [A] per motor (Model::motors order), turned into the
  /// tension of the motor's tendon by the one motor model (tendonTensionFromDeviceCurrent).
  kCurrent,
};

/// Input held over one control interval (zero-order hold).
struct Input {
  TensionCommand mode{TensionCommand::kTension};
  VectorX tension;  ///< commanded tension per tendon [N]; negatives are clamped to 0 (tendons pull)
  VectorX current_a;  ///< commanded device current per motor [A] (mode kCurrent)
  VectorX tau;        ///< external generalised force over q (nq) [N·m, N]; empty = none

  /// Zero input sized for `model` (tendons, motors, nq).
  static Input zero(const Model& model);
};

/// Plant options. The defaults are the real motor (docs/actuators.md); both false is the "ideal
/// actuator" variant (only the device current limit of current commands remains).
struct PlantOptions {
  /// Cap each tendon's held tension at its motor's peak torque over the spool radius
  /// (peakTorque(): the stall torque at the supply voltage), for tension and current commands.
  bool torque_limit{true};
  /// The torque–speed line: while tendon j retracts at s_j = J_T(:,j)ᵀ q̇ > 0, its tension is at
  /// most availableTension(motor, s_j) = (τ_stall / r)(1 − s_j / (r ω₀)), 0 from the no-load speed
  /// on (the motor cannot pull faster than it turns). Tendons without a motor, or motors with
  /// speed_limit 0, are not limited. The Jacobians include the line's slope (jacobian()): the
  /// implicit integrators then take the stiff damping it adds in their stride.
  bool speed_limit{true};
};

/// Control intervals in which an actuator limit bound, per kind (counted by loop::SimBackend).
struct SaturationCounts {
  long current{0};  ///< a goal current at ±current_limit (the device's Current Limit)
  long tension{0};  ///< a held tension capped at the stall torque (PlantOptions::torque_limit)
  long speed{0};    ///< the torque–speed line lowered a tension at the end of the interval
  [[nodiscard]] bool any() const noexcept { return current > 0 || tension > 0 || speed > 0; }
};

/// Continuous dynamics of one robot with its motors. Owns its Data; not thread-safe.
class Plant {
 public:
  /// `model` must outlive the plant.
  explicit Plant(const Model& model, PlantOptions options = {});

  [[nodiscard]] const Model& model() const noexcept { return *model_; }
  [[nodiscard]] int nq() const noexcept { return nq_; }
  [[nodiscard]] int stateSize() const noexcept { return 2 * nq_; }
  [[nodiscard]] int numTendons() const noexcept { return num_tendons_; }
  [[nodiscard]] const PlantOptions& options() const noexcept { return options_; }

  /// Holds `u`: converts device currents to tensions (motor model), clamps tensions to ≥ 0 and
  /// (torque_limit) to the stall torque, stores τ_ext. Sizes must match (tension: numTendons(),
  /// current: model.numMotors(), or empty = 0; tau: nq or empty). No allocation.
  void setInput(const Input& u) noexcept;
  /// Held tensions after current conversion and clamping, before the speed limit [N].
  [[nodiscard]] const VectorX& heldTension() const noexcept { return held_tension_; }
  /// Tendons whose held tension the last setInput() capped at the stall torque.
  [[nodiscard]] int torqueLimitedTendons() const noexcept { return torque_limited_; }
  /// Tensions actually applied at the last rhs() call (after the speed limit) [N].
  [[nodiscard]] const VectorX& appliedTension() const noexcept { return applied_tension_; }
  /// Tendons whose tension the torque–speed line lowered at the last generalizedForce() call.
  [[nodiscard]] int speedLimitedTendons() const noexcept { return speed_limited_; }

  /// Generalised force τ = J_T F_eff(q̇) + τ_ext at state x; result in an internal buffer.
  const VectorX& generalizedForce(const ConstVectorRef& x) noexcept;
  /// ẋ = f(x) with the held input. No allocation.
  void rhs(const ConstVectorRef& x, VectorRef xdot) noexcept;
  /// ∂f/∂x (2nq × 2nq) = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]] at x (forwardDynamicsJacobians with τ at its
  /// value at x). ∂q̈/∂q̇ includes τ's dependence on q̇ through the torque–speed line: a tendon j on
  /// its sloped part adds M⁻¹ J_j (∂F_j/∂s_j) J_jᵀ (availableTensionSlope; J_T is constant), the
  /// stiff damping that makes the line costly to integrate without it. Allocates.
  void jacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> jac);
  /// The block ∂q̈/∂q̇ of ∂f/∂x alone (nq × nq): −M⁻¹(2C + D), exact and cheap (one evaluation of
  /// the C matrix), plus the torque–speed line's term as in jacobian(). No allocation.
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
  std::vector<int> tendon_motor_;  ///< motor index per tendon; −1 = none
  VectorX max_tension_;            ///< per tendon [N]: peak torque / spool radius; +inf = none
  VectorX held_tension_;
  VectorX applied_tension_;
  VectorX tau_ext_;
  VectorX tau_;
  MatrixX dqdd_dq_;
  MatrixX dqdd_dv_;
  MatrixX line_scratch_;  ///< nq × nq: J_T diag(∂F/∂s) J_Tᵀ, then M⁻¹ of it
  /// Adds the torque–speed line's ∂q̈/∂q̇ term at x (needs data_.M_factor at x and
  /// applied_tension_ from generalizedForce(x)). No allocation.
  void addSpeedLineTerm(const ConstVectorRef& x, Eigen::Ref<MatrixX> dqdd_dv) noexcept;
  int torque_limited_{0};
  int speed_limited_{0};
  long rhs_count_{0};
  long jacobian_count_{0};
};

}  // namespace softshape::sim
