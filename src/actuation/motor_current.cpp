#include "softshape/actuation/motor_current.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace softshape {

CurrentStatus tensionToCurrentLsb(const MotorConstants& motor,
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

double currentLsbToAmpere(const MotorConstants& motor, std::int32_t current_lsb) noexcept {
  return static_cast<double>(motor.direction) * static_cast<double>(current_lsb) *
         motor.current_unit;
}

double currentLsbToTension(const MotorConstants& motor, std::int32_t current_lsb) noexcept {
  return currentLsbToAmpere(motor, current_lsb) * motor.torque_constant / motor.spool_radius;
}

Expected<CurrentConverter> CurrentConverter::create(const Model& model) {
  return build(model);
}

CurrentConverter::CurrentConverter(const Model& model) : CurrentConverter(build(model).value()) {}

Expected<CurrentConverter> CurrentConverter::build(const Model& model) {
  const std::string src =
      model.description.source.empty() ? std::string("robot") : model.description.source;
  CurrentConverter c;
  const auto& motors = model.description.motors;
  for (std::size_t i = 0; i < motors.size(); ++i) {
    const MotorDescription& d = motors[i];
    const std::string f = src + ": motors[" + std::to_string(i) + "] '" + d.name + "'";
    auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (!positive(d.spool_radius))
      return Error{f + ".spool_radius: value " + std::to_string(d.spool_radius) +
                   " m: expected > 0 m"};
    if (!positive(d.torque_constant))
      return Error{f + ".torque_constant: value " + std::to_string(d.torque_constant) +
                   " N*m/A: expected > 0 N*m/A"};
    if (!positive(d.current_unit))
      return Error{f + ".current_unit: value " + std::to_string(d.current_unit) +
                   " A: expected > 0 A"};
    if (d.current_limit <= 0)
      return Error{f + ".current_limit: value " + std::to_string(d.current_limit) +
                   " LSB: expected > 0 LSB"};
    if (d.direction != 1 && d.direction != -1)
      return Error{f + ".direction: value " + std::to_string(d.direction) + ": expected +1 or -1"};
    c.motors_.push_back(MotorConstants{
        d.spool_radius, d.torque_constant, d.current_unit, d.current_limit, d.direction});
  }
  const auto& tendons = model.description.tendons;
  std::vector<int> used(motors.size(), -1);
  for (std::size_t j = 0; j < tendons.size(); ++j) {
    const int m = tendons[j].motor;
    const std::string f = src + ": tendons[" + std::to_string(j) + "].motor";
    if (m < 0 || m >= static_cast<int>(motors.size()))
      return Error{f + ": value " + std::to_string(m) + ": expected a motor index in 0.." +
                   std::to_string(static_cast<int>(motors.size()) - 1)};
    if (used[static_cast<std::size_t>(m)] >= 0)
      return Error{f + ": motor " + std::to_string(m) + " already drives tendons[" +
                   std::to_string(used[static_cast<std::size_t>(m)]) +
                   "]: expected one tendon per motor"};
    used[static_cast<std::size_t>(m)] = static_cast<int>(j);
    c.tendon_motor_.push_back(m);
  }
  return c;
}

int CurrentConverter::motorOfTendon(int tendon) const noexcept {
  SOFTSHAPE_DEMAND(tendon >= 0 && tendon < numTendons());
  return tendon_motor_[static_cast<std::size_t>(tendon)];
}

const MotorConstants& CurrentConverter::motor(int index) const noexcept {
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
