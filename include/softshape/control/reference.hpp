#pragma once
// Set-point sequences as references for the shape regulators: a list of targets with hold
// times → q̄_a(t). Targets are given either on the actuated coordinates (q̄_a directly) or, for a
// robot with passive segments, on the passive coordinates (q̄_u): then every target is converted
// once at setup by solveUnderactuatedReference (docs/model.md §6) and the resulting q̄_a cached, so
// the per-tick lookup never solves anything.

#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/dynamics/equilibrium.hpp"
#include "softshape/model/model.hpp"

namespace softshape::control {

enum class TargetSpace {
  kActuated,  ///< targets are q̄_a (numActuated, ordered as model.actuated_indices)
  kPassive,   ///< targets are q̄_u (numUnactuated, ordered as model.unactuated_indices)
};

/// One set-point held for `hold_time` seconds (> 0; +inf allowed for the last one).
struct Setpoint {
  VectorX target;
  double hold_time{0.0};  ///< [s]
};

class SetpointReference {
 public:
  /// Validates sizes, finiteness and hold times and, for kPassive, solves the actuated reference of
  /// every target (warm-started from the previous solution, δL of the actuated segments from
  /// `actuated_guess`, default 0). Fails with a message naming the target index, its value and the
  /// solver's status when a target is infeasible.
  [[nodiscard]] static Expected<SetpointReference> create(
      const Model& model,
      const std::vector<Setpoint>& setpoints,
      TargetSpace space = TargetSpace::kActuated,
      const EquilibriumOptions& options = {},
      const VectorX* actuated_guess = nullptr);

  [[nodiscard]] int size() const noexcept { return static_cast<int>(q_bar_a_.size()); }
  /// Index of the target active at time t [s] (t < 0 → 0; past the end → the last).
  [[nodiscard]] int indexAt(double t) const noexcept;
  /// q̄_a active at time t. No allocation.
  [[nodiscard]] const VectorX& actuatedAt(double t) const noexcept {
    return q_bar_a_[static_cast<std::size_t>(indexAt(t))];
  }
  /// Cached q̄_a, full q̄ (nq) and steady actuation τ̄_a = G_a(q̄) + K_aa q̄_a of target i.
  [[nodiscard]] const VectorX& actuated(int i) const {
    return q_bar_a_.at(static_cast<std::size_t>(i));
  }
  [[nodiscard]] const VectorX& full(int i) const { return q_bar_.at(static_cast<std::size_t>(i)); }
  [[nodiscard]] const VectorX& steadyTorque(int i) const {
    return tau_bar_a_.at(static_cast<std::size_t>(i));
  }
  /// Start time of target i [s].
  [[nodiscard]] double startTime(int i) const {
    return start_times_.at(static_cast<std::size_t>(i));
  }

 private:
  std::vector<VectorX> q_bar_a_;
  std::vector<VectorX> q_bar_;
  std::vector<VectorX> tau_bar_a_;
  std::vector<double> start_times_;
};

}  // namespace softshape::control
