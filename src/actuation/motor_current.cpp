#include "softshape/actuation/motor_current.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace softshape {

CurrentStatus tensionToCurrentLsb(const MotorModel& motor,
                                  double tension,
                                  std::int32_t& current_lsb) noexcept {
  if (!std::isfinite(tension)) {
    current_lsb = 0;
    return CurrentStatus::kInvalid;
  }
  const double ampere = tension * motor.spool_radius / motor.torque_constant;
  const double lsb = std::round(ampere / motor.current_unit) * static_cast<double>(motor.direction);
  const double limit = static_cast<double>(motor.current_limit);
  if (lsb > limit) {
    current_lsb = motor.current_limit;
    return CurrentStatus::kClamped;
  }
  if (lsb < -limit) {
    current_lsb = -motor.current_limit;
    return CurrentStatus::kClamped;
  }
  current_lsb = static_cast<std::int32_t>(lsb);
  return CurrentStatus::kOk;
}

std::int32_t deviceCurrentToLsb(const MotorModel& motor, double device_current_a) noexcept {
  if (!std::isfinite(device_current_a)) return 0;
  const double limit = static_cast<double>(motor.current_limit);
  return static_cast<std::int32_t>(
      std::clamp(std::round(device_current_a / motor.current_unit), -limit, limit));
}

double tendonTensionFromDeviceCurrent(const MotorModel& motor, double device_current_a) noexcept {
  const double f = currentLsbToTension(motor, deviceCurrentToLsb(motor, device_current_a));
  return f > 0.0 ? f : 0.0;
}

double currentLsbToAmpere(const MotorModel& motor, std::int32_t current_lsb) noexcept {
  return static_cast<double>(motor.direction) * static_cast<double>(current_lsb) *
         motor.current_unit;
}

double currentLsbToTension(const MotorModel& motor, std::int32_t current_lsb) noexcept {
  return currentLsbToAmpere(motor, current_lsb) * motor.torque_constant / motor.spool_radius;
}

double peakTorque(const MotorModel& motor) noexcept {
  if (motor.stall_torque > 0.0) return motor.stall_torque;
  return motor.torque_constant * static_cast<double>(motor.current_limit) * motor.current_unit;
}

double outputTorqueFromCurrent(const MotorModel& motor, double ampere) noexcept {
  if (!std::isfinite(ampere)) return 0.0;
  const double cap = peakTorque(motor);
  return std::clamp(ampere * motor.torque_constant, -cap, cap);
}

double availableTorque(const MotorModel& motor, double speed) noexcept {
  const double peak = peakTorque(motor);
  if (!(speed > 0.0) || !(motor.speed_limit > 0.0)) return peak;
  return peak * std::max(0.0, 1.0 - speed / motor.speed_limit);
}

double availableTension(const MotorModel& motor, double retraction_speed) noexcept {
  return availableTorque(motor, retraction_speed / motor.spool_radius) / motor.spool_radius;
}

double availableTensionSlope(const MotorModel& motor, double retraction_speed) noexcept {
  if (!(motor.speed_limit > 0.0) || !(retraction_speed > 0.0)) return 0.0;
  const double no_load = motor.spool_radius * motor.speed_limit;  // [m/s]
  if (!(retraction_speed < no_load)) return 0.0;
  return -peakTorque(motor) / (motor.spool_radius * no_load);
}

Expected<CurrentConverter> CurrentConverter::create(const Model& model) {
  return build(model);
}

CurrentConverter::CurrentConverter(const Model& model) : CurrentConverter(build(model).value()) {}

Expected<CurrentConverter> CurrentConverter::build(const Model& model) {
  CurrentConverter c;
  c.motors_ = model.motors;
  for (std::size_t j = 0; j < model.tendons.size(); ++j) {
    const int m = model.tendons[j].motor;
    if (m < 0 || m >= model.numMotors())
      return Error{model.source + ": tendons[" + std::to_string(j) + "] '" + model.tendons[j].name +
                   "'.motor: none: expected a motor driving every tendon (a motor index in 0.." +
                   std::to_string(model.numMotors() - 1) + ")"};
    c.tendon_motor_.push_back(m);
  }
  return c;
}

int CurrentConverter::motorOfTendon(int tendon) const noexcept {
  SOFTSHAPE_DEMAND(tendon >= 0 && tendon < numTendons());
  return tendon_motor_[static_cast<std::size_t>(tendon)];
}

const MotorModel& CurrentConverter::motor(int index) const noexcept {
  SOFTSHAPE_DEMAND(index >= 0 && index < numMotors());
  return motors_[static_cast<std::size_t>(index)];
}

CurrentStatus CurrentConverter::tensionsToCurrents(const ConstVectorRef& tensions,
                                                   Eigen::Ref<Eigen::VectorXi> current_lsb,
                                                   CurrentReport& report) const noexcept {
  SOFTSHAPE_DEMAND(tensions.size() == numTendons());
  SOFTSHAPE_DEMAND(current_lsb.size() == numMotors());
  report = CurrentReport{};
  current_lsb.setZero();
  for (std::size_t j = 0; j < tendon_motor_.size(); ++j) {
    const int m = tendon_motor_[j];
    std::int32_t lsb = 0;
    const CurrentStatus s = tensionToCurrentLsb(
        motors_[static_cast<std::size_t>(m)], tensions[static_cast<Index>(j)], lsb);
    current_lsb[m] = lsb;
    if (s == CurrentStatus::kClamped) ++report.clamped;
    if (s == CurrentStatus::kInvalid) ++report.invalid;
  }
  report.status = report.invalid > 0   ? CurrentStatus::kInvalid
                  : report.clamped > 0 ? CurrentStatus::kClamped
                                       : CurrentStatus::kOk;
  return report.status;
}

void CurrentConverter::currentsToTensions(const Eigen::Ref<const Eigen::VectorXi>& current_lsb,
                                          VectorRef tensions) const noexcept {
  SOFTSHAPE_DEMAND(current_lsb.size() == numMotors());
  SOFTSHAPE_DEMAND(tensions.size() == numTendons());
  for (std::size_t j = 0; j < tendon_motor_.size(); ++j) {
    const int m = tendon_motor_[j];
    tensions[static_cast<Index>(j)] =
        currentLsbToTension(motors_[static_cast<std::size_t>(m)], current_lsb[m]);
  }
}

}  // namespace softshape
