#pragma once
// SimulatedRobot: the simulated plant (sim::Plant) of a Model behind the hw::VirtualPlant seam, so
// the device emulators (virtual Dynamixel bus, virtual BNO055) can be driven by the simulator
// (docs/architecture.md, backends). Current mode: each motor's held device current [A] → tendon
// tension through the one motor model (tendonTensionFromDeviceCurrent).

#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "softshape/core/types.hpp"
#include "softshape/hw/emulators/virtual_plant.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sensing/encoders.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"

namespace softshape::twin {

/// Options of a SimulatedRobot.
struct SimulatedRobotOptions {
  sim::IntegratorKind integrator{sim::kDefaultIntegrator};
  sim::PlantOptions plant{};
  /// Lockstep mode: advanceTo() from the emulators is ignored and only stepTo() moves the plant
  /// (tests with a FakeClock: the loop decides when time passes). Otherwise advanceTo() integrates
  /// in the emulators' (real) time.
  bool lockstep{false};
  /// Initial state x = (q, q̇) (2 nq); empty = straight and at rest.
  VectorX initial_state{};
  /// Shaft angle [rad] of every motor at q = 0 (the encoder's arbitrary zero).
  double motor_zero_angle{0.0};
};

/// A thread-safe simulated robot with motors and IMUs (hw::VirtualPlant).
///
/// Motor k is model.motors[k]; its shaft angle follows the tendon lengths
/// (TendonEncoderMap::motorAnglesFromConfiguration), its velocity is dθ/dq · q̇, its current is the
/// held commanded current. IMU k is model.imus[k]: world orientation of its segment's
/// tip (sim::segmentTipOrientation) composed with its mount (R_world_imu = R_world_tip · mount).
class SimulatedRobot final : public hw::VirtualPlant {
 public:
  /// `model` must outlive the robot. Throws SetupError on an invalid model/motor layout or an
  /// initial state of the wrong size.
  explicit SimulatedRobot(const Model& model, SimulatedRobotOptions options = {});
  ~SimulatedRobot() override;

  [[nodiscard]] std::size_t motorCount() const noexcept override;
  [[nodiscard]] std::size_t imuCount() const noexcept override;
  void setCommandedCurrent(std::size_t motor, double current_a) noexcept override;
  /// Integrates to t_s (no-op in lockstep mode, while frozen only the time moves).
  void advanceTo(double t_s) noexcept override;
  [[nodiscard]] hw::MotorSample motorSample(std::size_t motor) const noexcept override;
  [[nodiscard]] Quaternion imuOrientation(std::size_t imu) const noexcept override;

  /// Integrates to t_s in any mode (the owner's clock in lockstep mode).
  void stepTo(double t_s) noexcept;
  /// While frozen, time advances but the state does not move (e.g. during device setup, so the
  /// start pose is exactly the initial state).
  void setFrozen(bool frozen) noexcept;

  /// Plant time [s].
  [[nodiscard]] double time() const noexcept;
  /// Copy of the state x = (q, q̇) (allocates).
  [[nodiscard]] VectorX state() const;
  /// Copy of q (allocates).
  [[nodiscard]] VectorX configuration() const;
  /// Number of failed integration intervals (state kept at the last good value).
  [[nodiscard]] long integrationFailures() const noexcept;
  [[nodiscard]] const Model& model() const noexcept { return *model_; }

 private:
  void advanceLocked(double t_s) noexcept;
  void refreshOutputsLocked() noexcept;

  const Model* model_;
  SimulatedRobotOptions options_;
  mutable std::mutex mutex_;
  sim::Plant plant_;
  std::unique_ptr<sim::Integrator> integrator_;
  TendonEncoderMap encoders_;
  Data data_;
  sim::Input input_;
  VectorX x_;
  VectorX command_a_;  ///< per motor, device direction [A]
  VectorX angles_;
  VectorX angle_rates_;
  VectorX scratch_q_;
  VectorX scratch_angles_;
  std::vector<Quaternion> imu_world_;
  double t_{0.0};
  bool frozen_{false};
  long failures_{0};
};

}  // namespace softshape::twin
