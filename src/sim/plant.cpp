#include "softshape/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include "softshape/core/assert.hpp"
#include "softshape/dynamics/dynamics.hpp"

namespace softshape::sim {

Input Input::zero(int num_tendons, int nq) {
  Input u;
  u.tension = VectorX::Zero(num_tendons);
  u.current_a = VectorX::Zero(num_tendons);
  u.tau = VectorX::Zero(nq);
  return u;
}

int currentToLsb(const MotorParams& motor, double current_a) noexcept {
  const double lsb = std::round(current_a / motor.current_unit);
  const double limit = static_cast<double>(motor.current_limit_lsb);
  return static_cast<int>(std::clamp(lsb, -limit, limit));
}

double tensionFromCurrent(const MotorParams& motor, double current_a) noexcept {
  const double current = static_cast<double>(currentToLsb(motor, current_a)) * motor.current_unit;
  return std::max(0.0, current * motor.torque_constant / motor.spool_radius);
}

Plant::Plant(const Model& model, PlantOptions options)
    : model_(&model),
      options_(std::move(options)),
      data_(model),
      nq_(model.nq),
      num_tendons_(static_cast<int>(model.tendon_jacobian.cols())),
      held_tension_(VectorX::Zero(model.tendon_jacobian.cols())),
      applied_tension_(VectorX::Zero(model.tendon_jacobian.cols())),
      tau_ext_(VectorX::Zero(model.nq)),
      tau_(VectorX::Zero(model.nq)),
      dqdd_dq_(MatrixX::Zero(model.nq, model.nq)),
      dqdd_dv_(MatrixX::Zero(model.nq, model.nq)) {
  SOFTSHAPE_DEMAND(model.tendon_jacobian.rows() == model.nq || num_tendons_ == 0);
  if (!options_.motors.empty()) {
    SOFTSHAPE_DEMAND(static_cast<int>(options_.motors.size()) == num_tendons_);
    motors_ = options_.motors;
  } else {
    motors_.assign(static_cast<std::size_t>(num_tendons_), MotorParams{});
    const auto& desc = model.description;
    for (int j = 0; j < num_tendons_ && j < static_cast<int>(desc.tendons.size()); ++j) {
      const int m = desc.tendons[static_cast<std::size_t>(j)].motor;
      if (m >= 0 && m < static_cast<int>(desc.motors.size())) {
        const auto& md = desc.motors[static_cast<std::size_t>(m)];
        MotorParams& p = motors_[static_cast<std::size_t>(j)];
        if (md.spool_radius > 0) p.spool_radius = md.spool_radius;
        if (md.torque_constant > 0) p.torque_constant = md.torque_constant;
        if (md.current_unit > 0) p.current_unit = md.current_unit;
        p.current_limit_lsb = md.current_limit;
        if (md.speed_limit > 0) p.speed_limit = md.speed_limit;
      }
    }
  }
}

void Plant::setInput(const Input& u) noexcept {
  for (int j = 0; j < num_tendons_; ++j) {
    double f = 0.0;
    if (u.mode == TensionCommand::kCurrent) {
      if (u.current_a.size() == num_tendons_) {
        f = tensionFromCurrent(motors_[static_cast<std::size_t>(j)], u.current_a[j]);
      }
    } else if (u.tension.size() == num_tendons_) {
      f = u.tension[j];
    }
    held_tension_[j] = (f > 0.0) ? f : 0.0;  // tendons only pull (NaN → 0 as well)
  }
  if (u.tau.size() == nq_) {
    tau_ext_ = u.tau;
  } else {
    tau_ext_.setZero();
  }
}

const VectorX& Plant::generalizedForce(const ConstVectorRef& x) noexcept {
  const auto v = x.tail(nq_);
  for (int j = 0; j < num_tendons_; ++j) {
    double f = held_tension_[j];
    if (options_.speed_limit && f > 0.0) {
      const MotorParams& m = motors_[static_cast<std::size_t>(j)];
      const double s_max = m.spool_radius * m.speed_limit;
      const double s = model_->tendon_jacobian.col(j).dot(v);  // retraction speed [m/s]
      if (s > s_max) {
        const double scale = 1.0 - (s - s_max) / (options_.speed_limit_band * s_max);
        f *= std::max(0.0, scale);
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
  jac.bottomRightCorner(nq_, nq_) = dqdd_dv_;
}

void Plant::velocityJacobian(const ConstVectorRef& x, Eigen::Ref<MatrixX> block) noexcept {
  ++jacobian_count_;
  softshape::velocityJacobian(*model_, data_, x.head(nq_), x.tail(nq_), block);
}

double Plant::energy(const ConstVectorRef& x) noexcept {
  return computeMechanicalEnergy(*model_, data_, x.head(nq_), x.tail(nq_));
}

}  // namespace softshape::sim
