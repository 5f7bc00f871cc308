#include "softshape/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/core/assert.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/math/small_dense.hpp"

namespace softshape::sim {

Input Input::zero(const Model& model) {
  Input u;
  u.tension = VectorX::Zero(model.numTendons());
  u.current_a = VectorX::Zero(model.numMotors());
  u.tau = VectorX::Zero(model.nq);
  return u;
}

Plant::Plant(const Model& model, PlantOptions options)
    : model_(&model),
      options_(options),
      data_(model),
      nq_(model.nq),
      num_tendons_(static_cast<int>(model.tendon_jacobian.cols())),
      tendon_motor_(static_cast<std::size_t>(model.tendon_jacobian.cols()), -1),
      max_tension_(
          VectorX::Constant(model.tendon_jacobian.cols(), std::numeric_limits<double>::infinity())),
      held_tension_(VectorX::Zero(model.tendon_jacobian.cols())),
      applied_tension_(VectorX::Zero(model.tendon_jacobian.cols())),
      tau_ext_(VectorX::Zero(model.nq)),
      tau_(VectorX::Zero(model.nq)),
      dqdd_dq_(MatrixX::Zero(model.nq, model.nq)),
      dqdd_dv_(MatrixX::Zero(model.nq, model.nq)),
      line_scratch_(MatrixX::Zero(model.nq, model.nq)) {
  SOFTSHAPE_DEMAND(model.tendon_jacobian.rows() == model.nq || num_tendons_ == 0);
  SOFTSHAPE_DEMAND(model.numTendons() == num_tendons_);
  for (int k = 0; k < model.numMotors(); ++k) {
    const MotorModel& motor = model.motors[static_cast<std::size_t>(k)];
    if (motor.tendon < 0 || motor.tendon >= num_tendons_) continue;
    tendon_motor_[static_cast<std::size_t>(motor.tendon)] = k;
    max_tension_[motor.tendon] = peakTorque(motor) / motor.spool_radius;
  }
}

void Plant::setInput(const Input& u) noexcept {
  held_tension_.setZero();
  if (u.mode == TensionCommand::kCurrent) {
    if (u.current_a.size() == model_->numMotors()) {
      for (int k = 0; k < model_->numMotors(); ++k) {
        const MotorModel& motor = model_->motors[static_cast<std::size_t>(k)];
        if (motor.tendon >= 0)
          held_tension_[motor.tendon] = tendonTensionFromDeviceCurrent(motor, u.current_a[k]);
      }
    }
  } else if (u.tension.size() == num_tendons_) {
    for (int j = 0; j < num_tendons_; ++j) {
      const double f = u.tension[j];
      held_tension_[j] = (f > 0.0) ? f : 0.0;  // tendons only pull (NaN → 0 as well)
    }
  }
  torque_limited_ = 0;
  if (options_.torque_limit) {
    for (int j = 0; j < num_tendons_; ++j) {
      if (held_tension_[j] > max_tension_[j]) {
        held_tension_[j] = max_tension_[j];
        ++torque_limited_;
      }
    }
  }
  if (u.tau.size() == nq_) {
    tau_ext_ = u.tau;
  } else {
    tau_ext_.setZero();
  }
}

const VectorX& Plant::generalizedForce(const ConstVectorRef& x) noexcept {
  const auto v = x.tail(nq_);
  speed_limited_ = 0;
  for (int j = 0; j < num_tendons_; ++j) {
    double f = held_tension_[j];
    const int k = tendon_motor_[static_cast<std::size_t>(j)];
    if (options_.speed_limit && f > 0.0 && k >= 0) {
      const MotorModel& motor = model_->motors[static_cast<std::size_t>(k)];
      const double s = model_->tendon_jacobian.col(j).dot(v);  // retraction speed [m/s]
      if (s > 0.0 && motor.speed_limit > 0.0) {
        const double cap = availableTension(motor, s);
        if (f > cap) {
          f = cap;
          ++speed_limited_;
        }
      }
    }
    applied_tension_[j] = f;
  }
  tau_ = tau_ext_;
  if (num_tendons_ > 0) tau_.noalias() += model_->tendon_jacobian * applied_tension_;
  return tau_;
}

void Plant::rhs(const ConstVectorRef& x, VectorRef xdot) noexcept {
  ++rhs_count_;
  const VectorX& tau = generalizedForce(x);
  const VectorX& qdd = forwardDynamics(*model_, data_, x.head(nq_), x.tail(nq_), tau);
  xdot.head(nq_) = x.tail(nq_);
  xdot.tail(nq_) = qdd;
}

void Plant::jacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> jac) {
  ++jacobian_count_;
  const VectorX& tau = generalizedForce(x);
  forwardDynamicsJacobians(*model_, data_, x.head(nq_), x.tail(nq_), tau, dqdd_dq_, dqdd_dv_);
  jac.setZero();
  jac.topRightCorner(nq_, nq_).setIdentity();
  jac.bottomLeftCorner(nq_, nq_) = dqdd_dq_;
  addSpeedLineTerm(x, dqdd_dv_);
  jac.bottomRightCorner(nq_, nq_) = dqdd_dv_;
}

void Plant::velocityJacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> block) noexcept {
  ++jacobian_count_;
  softshape::velocityJacobian(*model_, data_, x.head(nq_), x.tail(nq_), block);
  if (!options_.speed_limit || num_tendons_ == 0) return;  // no line: τ does not depend on q̇
  (void)generalizedForce(x);  // the applied tensions at x, which addSpeedLineTerm reads
  addSpeedLineTerm(x, block);
}

void Plant::addSpeedLineTerm(const ConstVectorRef& x, Eigen::Ref<MatrixX> dqdd_dv) noexcept {
  if (!options_.speed_limit || num_tendons_ == 0) return;
  const auto v = x.tail(nq_);
  bool any = false;
  for (int j = 0; j < num_tendons_; ++j) {
    const int k = tendon_motor_[static_cast<std::size_t>(j)];
    // On the line: the applied tension is the line's value, below the held demand.
    if (k < 0 || !(applied_tension_[j] < held_tension_[j]) || !(applied_tension_[j] > 0.0))
      continue;
    const auto col = model_->tendon_jacobian.col(j);
    const double slope =
        availableTensionSlope(model_->motors[static_cast<std::size_t>(k)], col.dot(v));
    if (slope == 0.0) continue;
    if (!any) line_scratch_.setZero();
    any = true;
    line_scratch_.noalias() += slope * col * col.transpose();
  }
  if (!any) return;
  for (int c = 0; c < nq_; ++c)
    math::choleskySolveInPlace(data_.M_factor.data(), nq_, line_scratch_.col(c).data());
  dqdd_dv += line_scratch_;
}

double Plant::energy(const ConstVectorRef& x) noexcept {
  return computeMechanicalEnergy(*model_, data_, x.head(nq_), x.tail(nq_));
}

}  // namespace softshape::sim
