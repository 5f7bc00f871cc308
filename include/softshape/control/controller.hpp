#pragma once
// Shape-regulation laws of the thesis §IV (eqs. 18–20) in the corrected notation of
// docs/model.md §7, acting on the actuated coordinates only:
//   ẽ = q̄_a − q_a  (n_a, ordered as model.actuated_indices), τ_a over the same coordinates.
//
//   PD        τ = K_P ẽ − K_D q̇_a
//   PID       τ = K_P ẽ − K_D q̇_a + K_I ∫ẽ dt
//   PD+       τ = K_P ẽ − K_D q̇_a + G_a(q) + K_aa q̄_a         (eq. 18: gravity at the current q,
//                                                               elasticity at the desired q̄_a)
//   PID+      τ = PD+ + K_I ∫ẽ dt                               (eq. 19)
//   P-SatI-D  τ = K_P ẽ − K_D q̇_a + K_I ∫ s_γ(ẽ) dt [+ G_a(q)]  (eq. 20)
//
// Decision (P-SatI-D gravity term): the thesis eq. 20 contains G_a(q); we keep it by default
// (ControllerConfig::psatid_gravity_compensation = true). Setting it to false gives the model-free
// form that relies on elastic dominance, the integral then absorbing gravity as well. Elasticity is
// never compensated by P-SatI-D: the integral absorbs K_aa q̄_a.
//
// Per-coordinate options (all diagonal; a single value is broadcast to every actuated coordinate):
// - deadband: |ẽ_i| < band_i ⇒ ẽ_i is treated as 0 for the P and I terms (the D term always acts).
//   This is a hard deadband (no shift outside the band), as in the thesis' "tolerance around the
//   set-point".
// - integral reset at zero crossing (switchable, off by default): when the (deadbanded) error of a
//   coordinate changes sign with respect to its last non-zero value, that coordinate's integral is
//   set to 0 before the new increment is added.
// - anti-windup: |K_I,i · I_i| ≤ integral_limit_i (torque units). kClamp integrates and clamps the
//   state to the bound; kConditional does not integrate while at the bound and the increment points
//   outwards (conditional integration), so the state never exceeds the bound either.
// The integral is rectangular (forward Euler) with the current error: I_k = I_{k−1} + dt · e_k
// (e_k = ẽ or s_γ(ẽ)), updated before τ is formed.

#include <string>
#include <string_view>

#include "softshape/control/saturation.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape::control {

enum class ControlLaw { kPd, kPid, kPdPlus, kPidPlus, kPSatIDTanh, kPSatIDPoly };

/// "pd", "pid", "pdplus", "pidplus", "psatid-tanh", "psatid-poly".
[[nodiscard]] const char* toString(ControlLaw law) noexcept;
/// The inverse of toString; Error lists the accepted names.
[[nodiscard]] Expected<ControlLaw> parseControlLaw(std::string_view name);
/// True for PID, PID+ and both P-SatI-D laws.
[[nodiscard]] bool hasIntegral(ControlLaw law) noexcept;

enum class AntiWindup {
  kNone,         ///< no bound on the integral
  kClamp,        ///< integrate, then clamp |K_I I| to integral_limit
  kConditional,  ///< skip the increment while at the bound and pushing outwards
};

/// Unvalidated controller settings. Vectors are either of size 1 (broadcast) or n_a.
struct ControllerConfig {
  ControlLaw law{ControlLaw::kPd};
  VectorX kp;  ///< K_P [N·m/rad for Δ, N/m for δL], > 0
  VectorX kd;  ///< K_D [N·m·s/rad, N·s/m], ≥ 0
  VectorX ki;  ///< K_I [N·m/(rad·s), N/(m·s)], > 0 for integral laws; ignored otherwise
  int p{2};    ///< exponent of s_p (psatid-poly only), integer ≥ 1
  /// γ of s_γ(y) = s(γ y)/γ [1/rad, 1/m], > 0; empty = 1 everywhere.
  VectorX saturation_scale;
  /// Deadband half-width [rad, m], ≥ 0; empty = no deadband.
  VectorX deadband;
  bool reset_integral_on_zero_crossing{false};
  AntiWindup anti_windup{AntiWindup::kNone};
  /// Bound on |K_I,i I_i| [N·m, N], > 0 (may be +inf); required when anti_windup != kNone.
  VectorX integral_limit;
  /// P-SatI-D only: include G_a(q) (thesis eq. 20). See the header comment.
  bool psatid_gravity_compensation{true};
};

/// Validated parameters, every vector sized n_a. Build with makeControllerParams().
struct ControllerParams {
  ControlLaw law{ControlLaw::kPd};
  int num_actuated{0};
  VectorX kp, kd, ki;
  int p{2};
  SaturationKind saturation{SaturationKind::kTanh};
  VectorX saturation_scale;
  VectorX deadband;
  bool reset_integral_on_zero_crossing{false};
  AntiWindup anti_windup{AntiWindup::kNone};
  VectorX integral_limit;               ///< +inf where unbounded
  bool gravity_compensation{false};     ///< adds G_a(q)
  bool elasticity_compensation{false};  ///< adds K_aa q̄_a
};

/// Validates `config` for `model` (broadcasting scalars); the Error names the gain, coordinate and
/// value, e.g. "kd[S1.dy] = -0.5: expected a finite value >= 0".
[[nodiscard]] Expected<ControllerParams> makeControllerParams(const Model& model,
                                                              const ControllerConfig& config);

/// Parses "kp=1.5,kd=0.6,ki=0.2,p=2" into `config` (keys kp, kd, ki, p; a gain may be given per
/// coordinate as "kp=1.5:1.5:200"). Whitespace around tokens is ignored. Does not validate ranges.
[[nodiscard]] Status parseGains(std::string_view text, ControllerConfig& config);

/// Factory by name: parseControlLaw(name) + parseGains(gains) + makeControllerParams. `base`
/// supplies the remaining options (deadband, anti-windup, …); its law and gains are overwritten.
/// kp and kd are required, ki for the integral laws; ki on a law without integral, or p on a law
/// other than psatid-poly, is an error.
[[nodiscard]] Expected<ControllerParams> makeController(const Model& model,
                                                        std::string_view name,
                                                        std::string_view gains,
                                                        const ControllerConfig& base = {});

/// Mutable controller memory, sized n_a.
struct ControllerState {
  ControllerState() = default;
  explicit ControllerState(const Model& model);
  explicit ControllerState(int num_actuated);

  VectorX integral;         ///< ∫ẽ dt or ∫s_γ(ẽ) dt [rad·s, m·s]
  VectorX last_error_sign;  ///< sign of the last non-zero deadbanded error (−1, 0, +1)
  VectorX error;            ///< deadbanded ẽ of the last tick (diagnostic)

  /// Zeroes the integral and the error memory.
  void reset() noexcept;
};

enum class ControlStatus {
  kOk,
  kIntegralLimited,  ///< τ valid; the anti-windup bound was active on at least one coordinate
  kNonFiniteInput,   ///< q, q̇, q̄_a or dt not finite (or dt < 0); τ_a set to 0, state unchanged
  kSizeMismatch,     ///< vector sizes do not match the model/params; τ_a untouched if mis-sized
};
[[nodiscard]] const char* toString(ControlStatus status) noexcept;
/// τ_a is usable (kOk or kIntegralLimited).
[[nodiscard]] inline bool isUsable(ControlStatus status) noexcept {
  return status == ControlStatus::kOk || status == ControlStatus::kIntegralLimited;
}

/// One controller tick. q, qdot over all nq coordinates [rad, m, rad/s, m/s]; q_bar_a and tau_a
/// over the actuated coordinates; dt [s] since the previous tick (the hold period). Calls
/// computeGravity(model, data, q) for the laws with gravity compensation. noexcept, no allocation.
[[nodiscard]] ControlStatus compute(const Model& model,
                                    Data& data,
                                    const ControllerParams& params,
                                    ControllerState& state,
                                    const ConstVectorRef& q,
                                    const ConstVectorRef& qdot,
                                    const ConstVectorRef& q_bar_a,
                                    double dt,
                                    VectorRef tau_a) noexcept;

/// τ_full (nq) = scatter of τ_a into the actuated indices, 0 on the passive coordinates.
void scatterActuated(const Model& model, const ConstVectorRef& tau_a, VectorRef tau_full) noexcept;
/// x_a (n_a) = gather of x (nq) at the actuated indices.
void gatherActuated(const Model& model, const ConstVectorRef& x, VectorRef x_a) noexcept;

}  // namespace softshape::control
