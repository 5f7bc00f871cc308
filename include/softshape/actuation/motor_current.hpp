#pragma once
// Tendon tension ↔ spool torque ↔ motor current ↔ device current units (docs/conventions.md
// "Tendons and actuation"):  τ_motor = F·r_spool [N·m],  I = τ_motor / k_t [A],
//   current_lsb = direction · round(I / current_unit), clamped to ±current_limit,
// and back: I = direction · current_lsb · current_unit, F = I·k_t / r_spool.
// The actuator limits of the same motor (docs/actuators.md): the output torque is capped at the
// stall torque τ_stall, and at output speed ω the available torque falls on the torque–speed line
// τ_stall · (1 − ω/ω₀) to 0 at the no-load speed ω₀ (MotorModel::speed_limit).

#include <cstdint>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

/// The constants of one tendon motor are softshape::MotorModel (model.hpp), validated by
/// buildModel(). Every conversion between tendon tension, spool torque, winding current, device
/// current [A] and device units [LSB] anywhere in softshape goes through the functions below; the
/// motor's `direction` is the only sign between device values and tendon pull.
/// Outcome of one conversion of a single value.
enum class [[nodiscard]] CurrentStatus{
    kOk,
    kClamped,  ///< the command exceeded ±current_limit and was clamped
    kInvalid,  ///< the tension was not finite: 0 LSB commanded
};

/// Tension F [N] → goal current [LSB] of one motor (rounded to nearest, clamped). noexcept.
CurrentStatus tensionToCurrentLsb(const MotorModel& motor,
                                  double tension,
                                  std::int32_t& current_lsb) noexcept;
/// Device current [A] → device command [LSB]: rounded to the nearest LSB and clamped to
/// ±current_limit (what the motor does with a goal current; non-finite → 0).
std::int32_t deviceCurrentToLsb(const MotorModel& motor, double device_current_a) noexcept;
/// Device command [LSB] → device current [A] (no sign applied: the value on the wire × unit).
inline double currentLsbToDeviceCurrent(const MotorModel& motor,
                                        std::int32_t current_lsb) noexcept {
  return static_cast<double>(current_lsb) * motor.current_unit;
}
/// Tension [N] a device current [A] exerts on the tendon: quantised and clamped as the motor
/// does (deviceCurrentToLsb), times direction·k_t/r_spool, and ≥ 0 (a current that unwinds leaves
/// the tendon slack). The plant, the twin and the rig's tension estimate all use this.
double tendonTensionFromDeviceCurrent(const MotorModel& motor, double device_current_a) noexcept;
/// Current [LSB] → tension [N] the motor exerts on its tendon (may be negative). noexcept.
double currentLsbToTension(const MotorModel& motor, std::int32_t current_lsb) noexcept;
/// Current [LSB] → current [A] (direction applied: positive winds the tendon).
double currentLsbToAmpere(const MotorModel& motor, std::int32_t current_lsb) noexcept;
/// Current [LSB] → spool torque [N·m] (direction applied: positive winds the tendon).
inline double currentLsbToTorque(const MotorModel& motor, std::int32_t current_lsb) noexcept {
  return currentLsbToAmpere(motor, current_lsb) * motor.torque_constant;
}
/// Spool torque [N·m] for a tension [N].
inline double tensionToTorque(const MotorModel& motor, double tension) noexcept {
  return tension * motor.spool_radius;
}
/// Quantisation step of one motor in tension terms [N per LSB].
inline double tensionPerLsb(const MotorModel& motor) noexcept {
  return motor.current_unit * motor.torque_constant / motor.spool_radius;
}

/// Largest output torque of the motor [N·m]: MotorModel::stall_torque when set, else the torque of
/// the device current limit k_t · current_limit · current_unit.
[[nodiscard]] double peakTorque(const MotorModel& motor) noexcept;
/// Output torque [N·m] of a winding current [A] (direction applied, positive winds): k_t · I,
/// capped at ±peakTorque(). Non-finite → 0.
[[nodiscard]] double outputTorqueFromCurrent(const MotorModel& motor, double ampere) noexcept;
/// Torque the motor can deliver at output speed ω [rad/s] (positive = winding): the torque–speed
/// line peakTorque() · (1 − ω/ω₀), ω₀ = speed_limit, clamped to [0, peakTorque()]. ω ≤ 0 (the
/// tendon pulls the spool back) and speed_limit 0 give peakTorque().
[[nodiscard]] double availableTorque(const MotorModel& motor, double speed) noexcept;
/// The same in tendon terms: the largest tension [N] at tendon retraction speed s [m/s]
/// (availableTorque(s / r_spool) / r_spool).
[[nodiscard]] double availableTension(const MotorModel& motor, double retraction_speed) noexcept;
/// d availableTension / d retraction_speed [N/(m/s)]: −peakTorque() / (r_spool² ω₀) on the line's
/// sloped part (0 < s < r_spool ω₀), 0 elsewhere (at rest or paying out, beyond the no-load speed,
/// speed_limit 0).
[[nodiscard]] double availableTensionSlope(const MotorModel& motor,
                                           double retraction_speed) noexcept;

/// Report of a vector conversion.
struct CurrentReport {
  CurrentStatus status{CurrentStatus::kOk};
  int clamped{0};  ///< number of motors whose command was clamped
  int invalid{0};  ///< number of non-finite tensions
};

/// Converts all tendon tensions to motor commands; built once from a Model.
/// Tendon j drives motor model.tendons[j].motor; each motor drives at most one tendon.
class CurrentConverter {
 public:
  /// Checks that every tendon has a motor (the constants were validated by buildModel); the Error
  /// names the tendon.
  [[nodiscard]] static Expected<CurrentConverter> create(const Model& model);
  /// Same, throwing SetupError.
  explicit CurrentConverter(const Model& model);

  /// Tendon tensions [N] (numTendons()) → goal currents [LSB] per motor (numMotors(), ordered as
  /// model.motors; motors with no tendon get 0). Never allocates.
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
  [[nodiscard]] const MotorModel& motor(int index) const noexcept;

 private:
  CurrentConverter() = default;
  static Expected<CurrentConverter> build(const Model& model);
  std::vector<MotorModel> motors_;
  std::vector<int> tendon_motor_;
};

}  // namespace softshape
