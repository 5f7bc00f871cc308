#pragma once
// ControlStack: the whole per-tick control path (docs/architecture.md), shared by the simulator,
// the virtual devices and the real rig — sensing → reference → controller → tendon allocation →
// motor currents. Built once (validated, allocates); tick() is noexcept and allocation-free.

#include <Eigen/Core>
#include <cstdint>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/actuation/tendon_allocator.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sensing/shape_estimator.hpp"

namespace softshape::control {

struct ControlStackOptions {
  EstimatorOptions estimator;  ///< IMU/encoder → q, q̇ (its sample_period is set from `period`)
  AllocatorOptions allocator;
  double period{0.01};  ///< control period [s] (100 Hz)
};

/// Everything one tick produced, preallocated by ControlStack::makeOutput().
struct ControlOutput {
  VectorX q;                    ///< estimated configuration (nq)
  VectorX qdot;                 ///< estimated velocity (nq)
  VectorX q_bar_a;              ///< actuated reference in force at this tick (n_a)
  VectorX tau_a;                ///< controller output over the actuated coordinates (n_a) [N·m, N]
  VectorX tensions;             ///< allocated tendon tensions (n_tendons) [N]
  Eigen::VectorXi current_lsb;  ///< goal currents per motor (n_motors) [LSB]
  EstimatorStatus estimator_status{EstimatorStatus::kOk};
  ControlStatus control_status{ControlStatus::kOk};
  AllocationStatus allocation_status{AllocationStatus::kOk};
  CurrentStatus current_status{CurrentStatus::kOk};
  AllocationReport allocation;
  CurrentReport currents;
};

/// Outcome of one tick: kOk, or the most important condition (the commands are still valid unless
/// kUnusable, in which case every goal current is 0).
enum class [[nodiscard]] TickStatus{
    kOk,
    kDegraded,  ///< a stage reported a condition (stale IMU, saturation, clamping, integral limit)
    kUnusable,  ///< the controller output was not usable (non-finite input): currents set to 0
};

class ControlStack {
 public:
  /// Validates the pieces together (sizes, tendons, motors, IMUs); the Error names the problem.
  [[nodiscard]] static Expected<ControlStack> create(const Model& model,
                                                     const ControllerParams& params,
                                                     SetpointReference reference,
                                                     const ControlStackOptions& options = {});

  /// Output buffers sized for this stack (allocates; call once at setup).
  [[nodiscard]] ControlOutput makeOutput() const;
  /// A measurement sized for this stack's model (allocates; call once at setup).
  [[nodiscard]] SensorMeasurement makeMeasurement() const;

  /// One control tick at measurement.time. Never allocates, never throws.
  TickStatus tick(const SensorMeasurement& measurement, ControlOutput& out) noexcept;

  /// Clears estimator and controller state (integrators, filters).
  void reset() noexcept;

  [[nodiscard]] const Model& model() const noexcept { return *model_; }
  [[nodiscard]] const ControllerParams& params() const noexcept { return params_; }
  [[nodiscard]] const SetpointReference& reference() const noexcept { return reference_; }
  /// Sensing calibration access (setup time): IMU mounts, encoder zero offsets.
  [[nodiscard]] ShapeEstimator& estimator() noexcept { return estimator_; }
  [[nodiscard]] const CurrentConverter& currentConverter() const noexcept { return currents_; }
  [[nodiscard]] const ControlStackOptions& options() const noexcept { return options_; }

 private:
  ControlStack(const Model& model,
               const ControllerParams& params,
               SetpointReference reference,
               ShapeEstimator estimator,
               TendonAllocator allocator,
               CurrentConverter currents,
               const ControlStackOptions& options);

  const Model* model_;
  ControllerParams params_;
  SetpointReference reference_;
  ShapeEstimator estimator_;
  TendonAllocator allocator_;
  CurrentConverter currents_;
  ControlStackOptions options_;
  ControllerState state_;
  Data data_;
};

}  // namespace softshape::control
