#include "softshape/twin/simulated_robot.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "softshape/core/assert.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/sim/sensors.hpp"

namespace softshape::twin {

namespace {
constexpr double kVelocityStep = 1e-6;  // [s] step of the directional derivative dθ/dq · q̇
}

SimulatedRobot::SimulatedRobot(const Model& model, SimulatedRobotOptions options)
    : model_(&model),
      options_(std::move(options)),
      plant_(model, options_.plant),
      integrator_(sim::makeIntegrator(options_.integrator, plant_.stateSize())),
      encoders_(TendonEncoderMap::create(model).value()),
      data_(model) {
  const int nq = model.nq;
  const auto n_motors = static_cast<Index>(model.motors.size());
  if (n_motors == 0) throw SetupError("SimulatedRobot: robot '" + model.name + "' has no motors");
  if (options_.initial_state.size() == 0) {
    x_ = VectorX::Zero(2 * nq);
  } else if (options_.initial_state.size() != 2 * nq) {
    throw SetupError("SimulatedRobot: initial_state has " +
                     std::to_string(options_.initial_state.size()) + " entries: expected " +
                     std::to_string(2 * nq));
  } else {
    x_ = options_.initial_state;
  }
  input_ = sim::Input::zero(model);
  input_.mode = sim::TensionCommand::kCurrent;
  command_a_ = VectorX::Zero(n_motors);
  angles_ = VectorX::Zero(n_motors);
  angle_rates_ = VectorX::Zero(n_motors);
  scratch_q_ = VectorX::Zero(nq);
  scratch_angles_ = VectorX::Zero(n_motors);
  imu_world_.assign(model.imus.size(), Quaternion::Identity());
  plant_.setInput(input_);
  refreshOutputsLocked();
}

SimulatedRobot::~SimulatedRobot() = default;

std::size_t SimulatedRobot::motorCount() const noexcept {
  return static_cast<std::size_t>(command_a_.size());
}

std::size_t SimulatedRobot::imuCount() const noexcept {
  return imu_world_.size();
}

void SimulatedRobot::setCommandedCurrent(std::size_t motor, double current_a) noexcept {
  std::lock_guard lock(mutex_);
  if (motor >= motorCount()) return;
  command_a_[static_cast<Index>(motor)] = std::isfinite(current_a) ? current_a : 0.0;
  // Device currents per motor; the plant's motor model applies direction and quantisation.
  input_.current_a = command_a_;
  plant_.setInput(input_);
}

void SimulatedRobot::advanceTo(double t_s) noexcept {
  if (options_.lockstep) return;
  std::lock_guard lock(mutex_);
  advanceLocked(t_s);
}

void SimulatedRobot::stepTo(double t_s) noexcept {
  std::lock_guard lock(mutex_);
  advanceLocked(t_s);
}

void SimulatedRobot::setFrozen(bool frozen) noexcept {
  std::lock_guard lock(mutex_);
  frozen_ = frozen;
}

void SimulatedRobot::advanceLocked(double t_s) noexcept {
  if (!(t_s > t_)) return;
  if (frozen_) {
    t_ = t_s;
    return;
  }
  VectorX x_next = x_;
  sim::AdvanceStatus status = sim::AdvanceStatus::kOk;
  try {
    status = integrator_->advance(plant_, x_next, t_, t_s, input_);
  } catch (...) {
    status = sim::AdvanceStatus::kSolverFailure;
  }
  if (status == sim::AdvanceStatus::kOk && x_next.allFinite()) {
    x_ = x_next;
  } else {
    ++failures_;
    integrator_->reset();
  }
  t_ = t_s;
  refreshOutputsLocked();
}

void SimulatedRobot::refreshOutputsLocked() noexcept {
  const int nq = model_->nq;
  const auto q = x_.head(nq);
  const auto v = x_.tail(nq);
  encoders_.motorAnglesFromConfiguration(q, angles_);
  scratch_q_ = q + kVelocityStep * v;
  encoders_.motorAnglesFromConfiguration(scratch_q_, scratch_angles_);
  angle_rates_ = (scratch_angles_ - angles_) / kVelocityStep;
  angles_.array() += options_.motor_zero_angle;
  const auto& imus = model_->imus;
  for (std::size_t k = 0; k < imus.size(); ++k) {
    const Quaternion tip = sim::segmentTipOrientation(*model_, data_, q, imus[k].segment);
    imu_world_[k] = (tip * imus[k].mount).normalized();
  }
}

hw::MotorSample SimulatedRobot::motorSample(std::size_t motor) const noexcept {
  std::lock_guard lock(mutex_);
  hw::MotorSample s;
  if (motor >= motorCount()) return s;
  const auto k = static_cast<Index>(motor);
  s.angle_rad = angles_[k];
  s.velocity_rad_s = angle_rates_[k];
  const auto& d = model_->motors[motor];
  const double limit = d.current_unit * static_cast<double>(d.current_limit);
  s.current_a = std::clamp(command_a_[k], -limit, limit);
  return s;
}

Quaternion SimulatedRobot::imuOrientation(std::size_t imu) const noexcept {
  std::lock_guard lock(mutex_);
  if (imu >= imu_world_.size()) return Quaternion::Identity();
  return imu_world_[imu];
}

double SimulatedRobot::time() const noexcept {
  std::lock_guard lock(mutex_);
  return t_;
}

VectorX SimulatedRobot::state() const {
  std::lock_guard lock(mutex_);
  return x_;
}

VectorX SimulatedRobot::configuration() const {
  std::lock_guard lock(mutex_);
  return x_.head(model_->nq);
}

long SimulatedRobot::integrationFailures() const noexcept {
  std::lock_guard lock(mutex_);
  return failures_;
}

}  // namespace softshape::twin
