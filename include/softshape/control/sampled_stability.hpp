#pragma once
// Stability of a sampled PD loop: the robot linearised about a held pose, the controller's
// torque held over each control period (zero-order hold), the loop's transition matrix over one
// period and its spectral radius (docs/reproduction.md "Sampled derivative").

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape::control {

/// The linearised sampled loop x_{k+1} = (Φ − Γ K_fb) x_k about (q*, q̇ = 0), x = (δq, δq̇).
struct SampledLoopAnalysis {
  /// Spectral radius of Φ − Γ K_fb [-]: the loop is (locally) stable iff it is < 1.
  double spectral_radius{0.0};
  /// The largest real part of the eigenvalues of the continuous loop A − B K_fb [1/s] (the same
  /// gains applied without sampling): < 0 iff the continuous-time loop is stable.
  double continuous_max_real{0.0};
  /// The same loop without the derivative gain: spectral radius [-].
  double spectral_radius_without_kd{0.0};
};

/// The PD loop τ_a = K_P (q̄_a − q_a) − K_D q̇_a on the actuated coordinates, sampled every
/// `period_s` [s] and held (zero-order hold), about the pose `q_star` held by the torque
/// τ* = G(q*) + K q* (the pose the loop regulates to; all coordinates of an all-actuated robot).
/// `kp` [N·m/rad or N/m] and `kd` [N·m·s/rad or N·s/m] are per actuated coordinate (size na) or one
/// value for all. Linearisation: ∂q̈/∂q by central differences of the exact dynamics, ∂q̈/∂q̇
/// exact (forwardDynamicsJacobians); discretisation exact (matrix exponential of the augmented
/// system). Errors: sizes, a period ≤ 0.
[[nodiscard]] Expected<SampledLoopAnalysis> analyseSampledPd(const Model& model,
                                                             const ConstVectorRef& q_star,
                                                             const ConstVectorRef& kp,
                                                             const ConstVectorRef& kd,
                                                             double period_s);

/// The derivative bound of one coordinate of inertia m [kg·m²/rad² or kg] and damping d ≥ 0
/// [N·m·s/rad or N·s/m] (no stiffness) under a velocity feedback −K_D q̇ held over T [s]: the
/// sampled velocity recursion v_{k+1} = (e^{−dT/m} − (K_D/d)(1 − e^{−dT/m})) v_k is stable iff
/// K_D < d · coth(dT/(2m)), which tends to 2m/T as d → 0. Returns that bound [same unit as K_D].
[[nodiscard]] double maxStableDerivativeGain(double m, double d, double period_s);

}  // namespace softshape::control
