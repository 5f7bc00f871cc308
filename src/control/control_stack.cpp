#include "softshape/control/control_stack.hpp"

#include <utility>

namespace softshape::control {

ControlStack::ControlStack(const Model& model,
                           const ControllerParams& params,
                           SetpointReference reference,
                           ShapeEstimator estimator,
                           TendonAllocator allocator,
                           CurrentConverter currents,
                           const ControlStackOptions& options)
    : model_(&model),
      params_(params),
      reference_(std::move(reference)),
      estimator_(std::move(estimator)),
      allocator_(std::move(allocator)),
      currents_(std::move(currents)),
      options_(options),
      state_(model),
      data_(model) {}

Expected<ControlStack> ControlStack::create(const Model& model,
                                            const ControllerParams& params,
                                            SetpointReference reference,
                                            const ControlStackOptions& options) {
  if (!(options.period > 0.0) || options.period > 1.0) {
    return Error{"control stack: period " + std::to_string(options.period) +
                 " s: expected 0 < period <= 1 s"};
  }
  if (params.num_actuated != model.numActuated()) {
    return Error{"control stack: controller built for " + std::to_string(params.num_actuated) +
                 " actuated coordinates, robot '" + model.name + "' has " +
                 std::to_string(model.numActuated())};
  }
  if (reference.size() < 1) return Error{"control stack: the reference has no set-point"};
  EstimatorOptions estimator_options = options.estimator;
  estimator_options.sample_period = options.period;
  auto estimator = ShapeEstimator::create(model, estimator_options);
  if (!estimator) return Error{"control stack: sensing: " + estimator.error().message};
  auto allocator = TendonAllocator::create(model, options.allocator);
  if (!allocator) return Error{"control stack: tendon allocation: " + allocator.error().message};
  auto currents = CurrentConverter::create(model);
  if (!currents) return Error{"control stack: motor currents: " + currents.error().message};
  ControlStackOptions stored = options;
  stored.estimator = estimator_options;
  return ControlStack(model,
                      params,
                      std::move(reference),
                      std::move(estimator).value(),
                      std::move(allocator).value(),
                      std::move(currents).value(),
                      stored);
}

ControlOutput ControlStack::makeOutput() const {
  ControlOutput out;
  out.q = VectorX::Zero(model_->nq);
  out.qdot = VectorX::Zero(model_->nq);
  out.q_bar_a = VectorX::Zero(model_->numActuated());
  out.tau_a = VectorX::Zero(model_->numActuated());
  out.tensions = VectorX::Zero(allocator_.numTendons());
  out.current_lsb = Eigen::VectorXi::Zero(currents_.numMotors());
  return out;
}

SensorMeasurement ControlStack::makeMeasurement() const {
  return SensorMeasurement(*model_);
}

TickStatus ControlStack::tick(const SensorMeasurement& measurement, ControlOutput& out) noexcept {
  // sensing → reference → controller → allocation → currents
  out.estimator_status = estimator_.update(measurement, out.q, out.qdot);
  out.q_bar_a = reference_.actuatedAt(measurement.time);
  out.control_status = compute(
      *model_, data_, params_, state_, out.q, out.qdot, out.q_bar_a, options_.period, out.tau_a);
  if (!isUsable(out.control_status)) {
    out.tau_a.setZero();
    out.tensions.setZero();
    out.current_lsb.setZero();
    return TickStatus::kUnusable;
  }
  out.allocation_status = allocator_.allocate(out.tau_a, out.tensions, out.allocation);
  out.current_status = currents_.tensionsToCurrents(out.tensions, out.current_lsb, out.currents);
  const bool degraded =
      out.estimator_status != EstimatorStatus::kOk || out.control_status != ControlStatus::kOk ||
      out.allocation_status != AllocationStatus::kOk || out.current_status != CurrentStatus::kOk;
  return degraded ? TickStatus::kDegraded : TickStatus::kOk;
}

void ControlStack::reset() noexcept {
  estimator_.reset();
  state_.reset();
}

}  // namespace softshape::control
