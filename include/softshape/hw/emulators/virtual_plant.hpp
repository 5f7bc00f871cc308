#pragma once
// The seam between device emulators and whatever moves (the simulator module implements it).

#include <cstddef>

#include "softshape/core/types.hpp"

namespace softshape::hw {

/// State of one motor's output shaft, in SI units, in the motor's own positive direction.
struct MotorSample {
  double angle_rad{0.0};       ///< output shaft angle [rad], multi-turn and continuous
  double velocity_rad_s{0.0};  ///< output shaft angular velocity [rad/s]
  double current_a{0.0};       ///< actual motor current [A]
};

/// What drives the virtual devices: a plant with motors (current in, shaft state out) and IMUs
/// (world orientation out).
///
/// Contract:
/// - Time `t_s` [s] is the emulator's monotonic time since it started. advanceTo() integrates the
///   plant up to `t_s`, holding the commanded currents constant; a `t_s` not later than the current
///   plant time is a no-op (several emulators may call it with their own clocks).
/// - setCommandedCurrent() takes effect from the current plant time on.
/// - Calls come from the emulator threads (one per virtual bus or IMU), possibly concurrently:
///   implementations must be thread-safe (a mutex around the state is enough).
/// - No call may block for long or throw.
class VirtualPlant {
 public:
  VirtualPlant() = default;
  VirtualPlant(const VirtualPlant&) = delete;
  VirtualPlant& operator=(const VirtualPlant&) = delete;
  VirtualPlant(VirtualPlant&&) = delete;
  VirtualPlant& operator=(VirtualPlant&&) = delete;
  virtual ~VirtualPlant() = default;

  /// Number of motors; motor indices are 0 .. motorCount() - 1.
  [[nodiscard]] virtual std::size_t motorCount() const noexcept = 0;
  /// Number of IMUs; IMU indices are 0 .. imuCount() - 1.
  [[nodiscard]] virtual std::size_t imuCount() const noexcept = 0;

  /// Commands the current [A] of motor `motor` (positive = the motor's positive direction).
  virtual void setCommandedCurrent(std::size_t motor, double current_a) noexcept = 0;
  /// Integrates the plant up to time `t_s` [s].
  virtual void advanceTo(double t_s) noexcept = 0;

  /// Output-shaft state of motor `motor` at the current plant time.
  [[nodiscard]] virtual MotorSample motorSample(std::size_t motor) const noexcept = 0;
  /// Orientation of IMU `imu` (sensor frame in the world frame) at the current plant time.
  [[nodiscard]] virtual Quaternion imuOrientation(std::size_t imu) const noexcept = 0;
};

}  // namespace softshape::hw
