#pragma once
// SimulatedRobot: the simulated plant (sim::Plant) of a Model behind the hw::VirtualPlant seam, so
// the device emulators (virtual Dynamixel bus, virtual BNO055) can be driven by the simulator
// (docs/architecture.md, backends). Current mode: each motor's held device current [A] → tendon
// tension through the one motor model (tendonTensionFromDeviceCurrent).

#include <array>
#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "softshape/core/clock.hpp"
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
  /// Longest slice [s] the real-time integration thread integrates before it publishes the state
  /// (startRealTime()): the most a reply's state can lag the emulators' time when the thread keeps
  /// up. Must be > 0.
  double realtime_step_s{1e-3};
  /// Initial state x = (q, q̇) (2 nq); empty = straight and at rest.
  VectorX initial_state{};
  /// Shaft angle [rad] of every motor at q = 0 (the encoder's arbitrary zero).
  double motor_zero_angle{0.0};
};

/// A thread-safe simulated robot with motors and IMUs (hw::VirtualPlant).
///
/// Two ways to move it. Synchronously: stepTo() (lockstep, the owner's clock) or advanceTo() (the
/// emulators' time) integrate on the caller's thread. In real time (startRealTime(), what the
/// emulated rig uses): a thread of the robot's own integrates in slices of at most
/// realtime_step_s and publishes the state after each; the emulators' calls only read the last
/// published state or queue a command, so a reply never waits for the integrator. A queued
/// command takes effect at the time it was given (the thread integrates up to that time with the
/// old currents first), so the trajectory does not depend on when the thread runs. A read
/// extrapolates the published state to the clock's time to first order (shaft angles by their
/// rates, IMU orientations by their angular velocities) over at most two slices: a state at most
/// one slice plus its compute time old while the thread keeps up, O(slice²) from the exact one;
/// a thread further behind answers its last state unextrapolated.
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
  /// Integrates to t_s (no-op in lockstep mode and in real time; while frozen only the time
  /// moves).
  void advanceTo(double t_s) noexcept override;
  [[nodiscard]] hw::MotorSample motorSample(std::size_t motor) const noexcept override;
  [[nodiscard]] Quaternion imuOrientation(std::size_t imu) const noexcept override;

  /// Integrates to t_s in any mode (the owner's clock in lockstep mode).
  void stepTo(double t_s) noexcept;
  /// Starts the real-time integration thread: robot time then runs with `clock` (which must run
  /// by itself, e.g. SteadyClock; it must outlive the robot), continuing from time(). Runs
  /// `on_thread_start` on the new thread first (e.g. its real-time scheduling). Throws SetupError
  /// in lockstep mode or when already started.
  void startRealTime(Clock& clock, std::function<void()> on_thread_start = {});
  /// Stops the real-time thread (the destructor does too); the robot is synchronous again.
  void stopRealTime() noexcept;
  /// Commands whose queue was full when given (real time): applied when the thread next ran,
  /// not at their own time. 0 while the thread keeps up.
  [[nodiscard]] long lateCommands() const noexcept;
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
  /// A command queued in real time: motor `motor` at `current_a` from robot time `t_s`.
  struct QueuedCommand {
    double t_s{0.0};
    std::size_t motor{0};
    double current_a{0.0};
  };
  static constexpr std::size_t kQueueCapacity = 512;

  // Integration side (step_mutex_): the plant, its input and the working state.
  void integrateTo(double t_s) noexcept;
  void applyCommand(std::size_t motor, double current_a) noexcept;
  /// Outputs of x_ into the published members (takes out_mutex_).
  void publish() noexcept;
  void realtimeThread(std::function<void()> on_thread_start) noexcept;
  [[nodiscard]] double clockTime() const noexcept;
  /// Time [s] from the published state to now that a read extrapolates over (real time; 0 else).
  [[nodiscard]] double readAheadLocked() const noexcept;

  const Model* model_;
  SimulatedRobotOptions options_;
  std::mutex step_mutex_;  ///< serialises integration; taken before out_mutex_
  sim::Plant plant_;
  std::unique_ptr<sim::Integrator> integrator_;
  TendonEncoderMap encoders_;
  Data data_;
  sim::Input input_;
  VectorX x_;                ///< working state (step_mutex_)
  VectorX x_next_;           ///< integrator output (step_mutex_)
  VectorX command_plant_a_;  ///< the plant's held currents per motor, device direction [A]
  VectorX angles_work_;
  VectorX rates_work_;
  VectorX scratch_q_;
  VectorX scratch_angles_;
  std::vector<Quaternion> imu_work_;
  std::vector<Vector3> imu_rate_work_;
  double t_{0.0};  ///< working time [s] (step_mutex_)

  // Published side (out_mutex_): what the emulators read, and the command queue.
  mutable std::mutex out_mutex_;
  VectorX x_pub_;
  VectorX command_a_;  ///< the latest commanded current per motor, device direction [A]
  VectorX angles_;
  VectorX angle_rates_;
  std::vector<Quaternion> imu_world_;
  std::vector<Vector3> imu_rate_;  ///< world angular velocity of each IMU [rad/s]
  double t_pub_{0.0};
  std::array<QueuedCommand, kQueueCapacity> queue_{};
  std::size_t queue_size_{0};
  VectorX overflow_a_;  ///< per motor, NaN = none: commands that found the queue full
  long late_commands_{0};

  std::atomic<bool> frozen_{false};
  std::atomic<long> failures_{0};
  std::atomic<bool> realtime_{false};
  std::atomic<bool> stop_{false};
  Clock* clock_{nullptr};
  Clock::TimePoint origin_{};  ///< clock time of robot time 0 (real time)
  std::thread thread_;
};

}  // namespace softshape::twin
