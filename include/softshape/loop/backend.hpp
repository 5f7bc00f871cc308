#pragma once
// What the closed loop talks to (docs/architecture.md "The closed loop and its backends"): a
// backend reads a measurement at the tick time, takes a command that it holds until the next
// tick, and lets time pass to the next tick. Three implementations exist: the in-process
// simulated plant (SimBackend, sim_backend.hpp), and the Dynamixel/BNO055 drivers on the virtual
// devices or on the hardware (rig module).
//
// Tiers: start() is set-up (allocates, returns Status with a message); read(), write() and
// advance() run every tick, are noexcept, never allocate and return a StageStatus.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sensing/shape_estimator.hpp"

namespace softshape::loop {

/// The two control paths of softshape, named the same in every command ("--path torque|stack").
enum class ControlPath {
  /// The controller sees the state (q, q̇, plus the backend's sensor noise) and its τ_a is applied
  /// as a generalised force on the actuated coordinates (ideal actuation; simulation only).
  kTorque,
  /// The whole control::ControlStack: IMU quaternions and motor encoders → shape estimator →
  /// controller → tendon allocation → goal currents [LSB] → motors (the rig's path).
  kStack,
};
/// "torque" or "stack".
[[nodiscard]] const char* toString(ControlPath path) noexcept;
/// Parses "torque" or "stack"; the Error names the value and the expected names.
[[nodiscard]] Expected<ControlPath> controlPathFromName(std::string_view name);

/// Outcome of one stage of one tick.
enum class [[nodiscard]] StageStatus{
    kOk,
    kDegraded,  ///< a stale or partial reading, a clamped command: the tick goes on
    kFailed,    ///< the backend cannot go on (integrator failure, lost device): the run stops
    /// The backend ended the run in order (end of a ramp-down after a stop request, a signal, the
    /// duration or a fault it handled safely): the tick is logged, then the run stops.
    kStopped,
};

/// What a backend measured at a tick; buffers sized once by ClosedLoop (makeReading()).
struct Reading {
  /// Stack path: IMU quaternions and sample times, motor shaft angles [rad], reading time [s].
  SensorMeasurement sensors;
  /// The backend's best knowledge of the state (nq each): the true state in simulation; NaN on
  /// devices, where the estimate is all there is. Used for the divergence watch and the log.
  VectorX q, qdot;
  /// Torque path: the state the controller is given (the true state plus sensor noise).
  VectorX q_measured, qdot_measured;
  /// Measured device current per motor [A] (NaN where not measured).
  VectorX current_a;
};

/// What the loop commands; held by the backend until the next tick.
struct Command {
  ControlPath path{ControlPath::kStack};
  Eigen::VectorXi current_lsb;  ///< goal current per motor [LSB] (stack path)
  VectorX tau;                  ///< generalised force over q (nq) [N·m, N] (torque path)
  // What the command was computed from (stack path), for a backend's safety checks:
  VectorX tensions;              ///< allocated tension per tendon [N]
  VectorX q_estimate;            ///< the estimator's configuration (nq)
  std::uint8_t stack_status{0};  ///< control::TickStatus of the tick
};

/// What the backend applies while it holds a command (after write()).
struct Applied {
  VectorX tension;    ///< tendon tension per tendon [N] (NaN where unknown)
  VectorX current_a;  ///< device current per motor as applied [A] (NaN where unknown)
};

/// A device set the closed loop can drive.
class Backend {
 public:
  virtual ~Backend() = default;
  Backend() = default;
  Backend(const Backend&) = delete;
  Backend& operator=(const Backend&) = delete;
  Backend(Backend&&) = delete;
  Backend& operator=(Backend&&) = delete;

  /// "sim", "virtual" or "devices" (written into the log metadata).
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  /// True when advance() waits for real time (timing columns are then measured).
  [[nodiscard]] virtual bool realTime() const noexcept = 0;
  /// Set-up before the first tick: checks the path is possible (e.g. a device rig cannot apply
  /// generalised forces), sizes buffers. The loop calls it once per run.
  [[nodiscard]] virtual Status start(const Model& controller_model, ControlPath path) = 0;
  /// The measurement at tick time t [s]; fills `reading` (sized by the loop).
  virtual StageStatus read(double t, Reading& reading) noexcept = 0;
  /// Holds `command` from t [s] until the next tick; reports what it applies in `applied`.
  virtual StageStatus write(double t, const Command& command, Applied& applied) noexcept = 0;
  /// Lets time pass from t to t_next [s] (integrates, or waits for the deadline).
  virtual StageStatus advance(double t, double t_next) noexcept = 0;
  /// After a successful advance(): the tension each tendon actually received over the hold just
  /// ended, averaged over it, into applied.tension (true), or false when the backend does not know
  /// it (devices: the default). The loop then amends the hold's logged F_ (docs/log-format.md).
  virtual bool appliedOverHold(Applied& /*applied*/) noexcept { return false; }
  /// Stack path, before the first control update: calibrates `estimator` for this backend. The
  /// default zeroes the encoders at the first reading (the robot starts straight); a rig applies
  /// the encoder offsets and IMU alignment it measured at set-up.
  [[nodiscard]] virtual Status calibrate(ShapeEstimator& estimator, const Reading& first) {
    return estimator.encoders().calibrate(first.sensors.motor_angles);
  }
  /// Names of the backend's own log columns, appended after the standard ones (set-up).
  [[nodiscard]] virtual std::vector<std::string> extraColumnNames() const { return {}; }
  /// The values of extraColumnNames() for the tick just written.
  virtual void extraColumns(std::span<double> /*out*/) const noexcept {}
  /// Every logged row as it is recorded (e.g. streamed to disk by a real-time backend).
  virtual void onRow(std::span<const double> /*row*/) noexcept {}
  /// After the last tick or a stop: zero current, torque off (devices); nothing in simulation.
  virtual void stop() noexcept {}
  /// Why the last kFailed happened (empty when it did not).
  [[nodiscard]] virtual std::string failureMessage() const { return {}; }
};

}  // namespace softshape::loop
