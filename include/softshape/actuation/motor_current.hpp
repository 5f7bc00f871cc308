#pragma once
// Tendon tension ↔ spool torque ↔ motor current ↔ device current units (docs/conventions.md
// "Tendons and actuation"):  τ_motor = F·r_spool [N·m],  I = τ_motor / k_t [A],
//   current_lsb = direction · round(I / current_unit), clamped to ±current_limit,
// and back: I = direction · current_lsb · current_unit, F = I·k_t / r_spool.

#include <cstdint>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

/// Constants of one tendon motor, SI (validated by CurrentConverter::create).
struct MotorConstants {
  double spool_radius{};         ///< r_spool [m], > 0
  double torque_constant{};      ///< k_t [N·m/A], > 0
  double current_unit{2.69e-3};  ///< [A per LSB], > 0
  int current_limit{648};        ///< [LSB], > 0
  int direction{1};              ///< +1 or −1: sign of the current that winds the tendon
};

/// Outcome of one conversion of a single value.
enum class [[nodiscard]] CurrentStatus{
    kOk,
    kClamped,  ///< the command exceeded ±current_limit and was clamped
    kInvalid,  ///< the tension was not finite: 0 LSB commanded
};

/// Tension F [N] → goal current [LSB] of one motor (rounded to nearest, clamped). noexcept.
CurrentStatus tensionToCurrentLsb(const MotorConstants& motor,
                                  double tension,
                                  std::int32_t& current_lsb) noexcept;
/// Current [LSB] → tension [N] the motor exerts on its tendon (may be negative). noexcept.
double currentLsbToTension(const MotorConstants& motor, std::int32_t current_lsb) noexcept;
/// Current [LSB] → current [A] (direction applied: positive winds the tendon).
double currentLsbToAmpere(const MotorConstants& motor, std::int32_t current_lsb) noexcept;
/// Current [LSB] → spool torque [N·m] (direction applied: positive winds the tendon).
inline double currentLsbToTorque(const MotorConstants& motor, std::int32_t current_lsb) noexcept {
  return currentLsbToAmpere(motor, current_lsb) * motor.torque_constant;
}
/// Spool torque [N·m] for a tension [N].
inline double tensionToTorque(const MotorConstants& motor, double tension) noexcept {
  return tension * motor.spool_radius;
}
/// Quantisation step of one motor in tension terms [N per LSB].
inline double tensionPerLsb(const MotorConstants& motor) noexcept {
  return motor.current_unit * motor.torque_constant / motor.spool_radius;
}

/// Report of a vector conversion.
struct CurrentReport {
  CurrentStatus status{CurrentStatus::kOk};
  int clamped{0};  ///< number of motors whose command was clamped
  int invalid{0};  ///< number of non-finite tensions
};

/// Converts all tendon tensions to motor commands; built once from a Model.
/// Tendon j drives motor model.description.tendons[j].motor; each motor drives at most one tendon.
class CurrentConverter {
 public:
  /// Validates the motors (radius, torque constant, unit, limit, direction) and the tendon→motor
  /// map; the Error names the field and value.
  [[nodiscard]] static Expected<CurrentConverter> create(const Model& model);
  /// Same, throwing SetupError.
  explicit CurrentConverter(const Model& model);

  /// Tendon tensions [N] (numTendons()) → goal currents [LSB] per motor (numMotors(), ordered as
  /// model.description.motors; motors with no tendon get 0). Never allocates.
  CurrentStatus tensionsToCurrents(const ConstVectorRef& tensions,
                                   Eigen::Ref<Eigen::VectorXi> current_lsb,
                                   CurrentReport& report) const noexcept;
  /// Motor currents [LSB] (numMotors()) → tendon tensions [N] (numTendons()). Never allocates.
  void currentsToTensions(const Eigen::Ref<const Eigen::VectorXi>& current_lsb,
                          VectorRef tensions) const noexcept;

  [[nodiscard]] int numTendons() const noexcept { return static_cast<int>(tendon_motor_.size()); }
  [[nodiscard]] int numMotors() const noexcept { return static_cast<int>(motors_.size()); }
  /// Motor index driving tendon j.
  [[nodiscard]] int motorOfTendon(int tendon) const noexcept;
  [[nodiscard]] const MotorConstants& motor(int index) const noexcept;

 private:
  CurrentConverter() = default;
  static Expected<CurrentConverter> build(const Model& model);
  std::vector<MotorConstants> motors_;
  std::vector<int> tendon_motor_;
};

}  // namespace softshape
