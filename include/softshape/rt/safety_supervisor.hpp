#pragma once
// A generic per-tick safety supervisor (docs/rig.md "Safety policy"): limits on commanded motor
// currents, tendon tensions, a workspace made of bound boxes on q, a watchdog on sensor age and on
// consecutive bus errors. It knows nothing about the robot beyond vectors. Faults that ramp down or
// disable torque latch until reset(); clamping is a per-tick correction and does not latch.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"

namespace softshape::rt {

/// What the loop must do this tick, in increasing severity.
enum class [[nodiscard]] SafetyAction : std::uint8_t{
    kOk = 0,             ///< send the commands as computed
    kClampCommands = 1,  ///< clamp the commanded currents to their limits, then send
    kRampDown = 2,       ///< scale the last commands to zero over ramp_down_ticks, then torque off
    kTorqueOff = 3,      ///< send zero and disable torque now
};

/// Why.
enum class SafetyReason : std::uint8_t {
  kNone = 0,
  kCurrentLimit,     ///< |commanded current| > max_abs_current (motor channel)
  kTensionBelowMin,  ///< tension < min_tension (tendon channel)
  kTensionAboveMax,  ///< tension > max_tension (tendon channel)
  kWorkspace,        ///< q is in none of the workspace boxes (coordinate channel)
  kSensorStale,      ///< sensor age > max_sensor_age (sensor channel)
  kSensorMissing,    ///< sensor age not finite: no sample yet or lost (sensor channel)
  kBusErrors,        ///< more than max_consecutive_bus_errors bus errors in a row
  kNonFinite,        ///< a NaN/inf current, tension or coordinate
  kInputSize,        ///< an input vector has the wrong size (a wiring bug; always torque off)
};

/// Which input vector `SafetyVerdict::channel` indexes.
enum class SafetyChannelGroup : std::uint8_t {
  kNone = 0,
  kMotor,
  kTendon,
  kCoordinate,
  kSensor,
  kBus
};

/// "no channel".
inline constexpr std::size_t kNoChannel = std::numeric_limits<std::size_t>::max();

[[nodiscard]] const char* toString(SafetyAction action) noexcept;
[[nodiscard]] const char* toString(SafetyReason reason) noexcept;
[[nodiscard]] const char* toString(SafetyChannelGroup group) noexcept;

/// The action taken for each reason. kNonFinite and kInputSize always give kTorqueOff.
struct SafetyPolicy {
  SafetyAction current_limit{SafetyAction::kClampCommands};
  SafetyAction tension_below_min{SafetyAction::kRampDown};
  SafetyAction tension_above_max{SafetyAction::kRampDown};
  SafetyAction workspace{SafetyAction::kRampDown};
  SafetyAction sensor_stale{SafetyAction::kRampDown};
  SafetyAction sensor_missing{SafetyAction::kTorqueOff};
  SafetyAction bus_errors{SafetyAction::kTorqueOff};

  [[nodiscard]] SafetyAction actionFor(SafetyReason reason) const noexcept;
};

/// An axis-aligned box lower <= q <= upper (entries may be ±inf for unbounded coordinates).
struct BoundBox {
  std::vector<double> lower;
  std::vector<double> upper;
};

/// Limits; every vector's size fixes the size of the matching input.
struct SafetyConfig {
  std::vector<double> max_abs_current;  ///< [A] per motor, > 0
  std::vector<double> min_tension;      ///< [N] per tendon
  std::vector<double> max_tension;      ///< [N] per tendon, >= min_tension
  /// q is admissible when it lies in at least one box; no boxes: q is not checked (nor needed).
  std::vector<BoundBox> workspace;
  std::vector<double> max_sensor_age;           ///< [s] per sensor, > 0
  std::uint32_t max_consecutive_bus_errors{0};  ///< tolerated errors in a row; one more is a fault
  std::uint32_t ramp_down_ticks{1};             ///< ticks from the fault to zero command, >= 1
  SafetyPolicy policy{};
};

/// Checks a SafetyConfig; the message names the field, the index, the value and the expected range.
[[nodiscard]] Status validateSafetyConfig(const SafetyConfig& config);

/// One tick's inputs: views on the caller's buffers (no copies).
struct SafetyInputs {
  std::span<const double> motor_current;   ///< [A] commanded goal current per motor
  std::span<const double> tendon_tension;  ///< [N] per tendon (commanded or estimated)
  std::span<const double> q;               ///< configuration (ignored when there are no boxes)
  std::span<const double> sensor_age;  ///< [s] since each sensor's last fresh sample; +inf: none
  bool bus_error{false};               ///< this tick's bus exchange failed
};

/// The supervisor's decision for one tick.
struct SafetyVerdict {
  SafetyAction action{SafetyAction::kOk};
  SafetyReason reason{SafetyReason::kNone};
  SafetyChannelGroup group{SafetyChannelGroup::kNone};
  std::size_t channel{kNoChannel};  ///< offending index within `group`'s vector
  double value{0.0};                ///< offending value (input size for kInputSize)
  double limit{0.0};                ///< the limit it broke (expected size for kInputSize)
  bool latched{false};              ///< the action comes from a latched fault
};

/// A readable one-line description of a verdict (allocates: outside the loop).
[[nodiscard]] std::string describe(const SafetyVerdict& verdict);

/// Per-tick safety checks with latching faults. check() and apply() are noexcept and never
/// allocate; all buffers are sized at construction.
///
/// Per tick: `v = supervisor.check(inputs); supervisor.apply(v, currents);` then send `currents`,
/// and disable torque when v.action == kTorqueOff. The worst finding of the tick wins; a finding
/// whose action is kRampDown or kTorqueOff latches (the latched fault only escalates, never
/// relaxes) until reset(). A latched kRampDown becomes kTorqueOff after ramp_down_ticks ticks.
class SafetySupervisor {
 public:
  /// Throws SetupError with validateSafetyConfig()'s message when the config is invalid.
  explicit SafetySupervisor(SafetyConfig config);

  /// Evaluates one tick.
  [[nodiscard]] SafetyVerdict check(const SafetyInputs& inputs) noexcept;

  /// Applies `verdict` to `commands` (one current per motor, [A]): kOk leaves them, kClampCommands
  /// clamps to ±max_abs_current (NaN → 0), kRampDown calls rampDown(), kTorqueOff zeroes them.
  void apply(const SafetyVerdict& verdict, std::span<double> commands) noexcept;

  /// Ramp-down output: on the first ramp tick the commands are captured (clamped); on the k-th
  /// ramp tick (k = 1 on the fault tick) they are written as captured·max(0, 1 − k/N), N =
  /// ramp_down_ticks, so they reach zero within N ticks (N = 1: zero at once). Outside a latched
  /// ramp-down it zeroes the commands.
  void rampDown(std::span<double> commands) noexcept;

  /// Clears the latched fault, the bus-error count and the ramp state.
  void reset() noexcept;

  /// True while a fault is latched.
  [[nodiscard]] bool faulted() const noexcept { return latched_.action >= SafetyAction::kRampDown; }
  /// The latched fault (action kOk when none).
  [[nodiscard]] const SafetyVerdict& latchedFault() const noexcept { return latched_; }
  /// Bus errors in a row up to the last check().
  [[nodiscard]] std::uint32_t consecutiveBusErrors() const noexcept { return bus_errors_in_row_; }
  [[nodiscard]] const SafetyConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::size_t motorCount() const noexcept { return config_.max_abs_current.size(); }
  [[nodiscard]] std::size_t tendonCount() const noexcept { return config_.min_tension.size(); }
  [[nodiscard]] std::size_t coordinateCount() const noexcept { return coordinate_count_; }
  [[nodiscard]] std::size_t sensorCount() const noexcept { return config_.max_sensor_age.size(); }

 private:
  void checkWorkspace(std::span<const double> q, SafetyVerdict& worst) const noexcept;

  SafetyConfig config_;
  std::size_t coordinate_count_{0};
  SafetyVerdict latched_{};
  std::uint32_t bus_errors_in_row_{0};
  std::uint32_t ramp_elapsed_{0};  ///< ramp ticks so far (1 on the fault tick)
  bool ramp_captured_{false};
  std::vector<double> ramp_start_;
};

}  // namespace softshape::rt
