#pragma once
// ClosedLoop: the one closed loop of softshape. Every command that runs a controller (simulate,
// experiment, tune, the identification data generator and run) goes through it. Per tick k at
// t_k = k·period, in four stages that can be called and tested one by one:
//   read   — backend.read(t): the measurement (and, in simulation, the true state);
//   update — torque path: control law on the measured state → τ_a → τ;
//            stack path:  control::ControlStack::tick (estimator → reference → controller →
//                         allocation → goal currents [LSB]);
//   write  — backend.write(t, command): held until t_{k+1};
//   log    — one row of the run log (runlog's standard columns, docs/log-format.md).
// then backend.advance(t_k, t_{k+1}). The run stops early on divergence (the state outside the
// model's validity domain — not finite, a segment length below L0/10, |Δ| above a turn — or a
// coordinate beyond the divergence bounds) or a backend failure; leaving the robot file's
// workspace limits is recorded, not a stop.
//
// Set-up (create, run's first allocation of the log) allocates; the tick stages never do.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "softshape/control/control_stack.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/loop/backend.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"
#include "softshape/model/validity.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/table.hpp"

namespace softshape::loop {

struct LoopOptions {
  ControlPath path{ControlPath::kStack};
  double period{0.01};   ///< control period [s], > 0
  double duration{5.0};  ///< run time [s], >= 0; ticks k = 0 … round(duration / period)
  /// Divergence: the run stops when some |Δx|, |Δy| exceeds this [rad] ...
  double divergence_angle{6.0};
  /// ... or some |δL| exceeds this fraction of the segment's rest length [-].
  double divergence_elongation_fraction{0.5};
  /// Stack path: estimator and allocator options (the estimator's sample period is `period`).
  control::ControlStackOptions stack{};
  /// Largest number of ticks a run may have (guards against a duration/period overflow).
  std::int64_t max_ticks{2'000'000};
  /// Keep every row in log() (simulation). False: log() holds the last row only and the rows go
  /// to Backend::onRow (a real-time backend streams them to disk).
  bool keep_log{true};
};

enum class LoopStatus {
  kCompleted,
  kDiverged,        ///< a coordinate left the divergence bounds or was not finite; log kept
  kBackendFailure,  ///< the backend failed (e.g. the integrator gave up); log kept
  kStopped,         ///< the backend ended the run in order (ramp-down done, fault handled)
};
[[nodiscard]] const char* toString(LoopStatus status) noexcept;

struct LoopResult {
  LoopStatus status{LoopStatus::kCompleted};
  std::string message;     ///< why the run stopped early (empty when completed)
  double end_time{0.0};    ///< time of the last logged tick [s]
  std::int64_t ticks{0};   ///< logged ticks
  long unusable_ticks{0};  ///< controller output not usable (command zeroed)
  long degraded_ticks{0};  ///< a stage reported a condition (stale IMU, clamped current, …)
  /// First time the state left the robot file's workspace limits (|Δ| > max_bending or δL
  /// outside [min_elongation, max_elongation]); empty when it never did.
  std::optional<double> workspace_exit_time;
  int workspace_exit_coordinate{-1};
  int diverged_coordinate{-1};
  double diverged_value{0.0};
  /// kDiverged: the state left the model's validity domain (findStateFault; docs/model.md §8);
  /// ok() when it left the divergence bounds of LoopOptions instead.
  StateCheck state_fault{};
};

/// The loop for one controller model, controller and reference; reusable for several runs.
class ClosedLoop {
 public:
  /// Validates the pieces (controller params for `model`, the stack when path is kStack, the
  /// options); the Error names the problem. `model` is the controller's (nominal) model and must
  /// outlive the loop.
  [[nodiscard]] static Expected<ClosedLoop> create(const Model& model,
                                                   const control::ControllerParams& params,
                                                   const control::SetpointReference& reference,
                                                   const LoopOptions& options);

  /// Runs from t = 0 to the duration on `backend`: begin(), tick() and Backend::advance() per
  /// tick, end(). The log is rebuilt (allocated once) at each run.
  LoopResult run(Backend& backend);

  /// For a caller that paces the ticks itself (a real-time loop): starts the backend, resets the
  /// controller and sizes the log (allocates). The Error says why the backend refused.
  [[nodiscard]] Status begin(Backend& backend);
  /// One whole tick at t [s]: read, (first tick: calibrate), update, write, log. Returns the
  /// worst stage status; kFailed and kStopped end the run (the result says why). noexcept, no
  /// allocation after begin().
  StageStatus tick(Backend& backend, double t, LoopResult& result) noexcept;
  /// Stops the backend (zero current, torque off on devices).
  void end(Backend& backend) noexcept;

  /// The run log: runlog's standard columns for the model (runlog::columnNames).
  [[nodiscard]] const runlog::Table& log() const noexcept { return log_; }
  [[nodiscard]] const LoopOptions& options() const noexcept { return options_; }
  [[nodiscard]] const Model& model() const noexcept { return *model_; }
  [[nodiscard]] const control::SetpointReference& reference() const noexcept { return reference_; }
  /// Number of ticks of a run: round(duration / period) + 1.
  [[nodiscard]] std::int64_t numTicks() const noexcept;

  // The stages of one tick (run() calls them in this order; public so each can be tested alone).
  /// Reads the backend at t; false when the reading diverged (the result says why).
  StageStatus read(Backend& backend, double t, LoopResult& result) noexcept;
  /// Computes the command from the last reading.
  void update(double t, LoopResult& result) noexcept;
  /// Sends the command.
  StageStatus write(Backend& backend, double t) noexcept;
  /// Appends the tick's row to the log (room reserved by run()).
  void record(Backend& backend, double t, double io_s, double compute_s) noexcept;
  /// After backend.advance() succeeded: when the backend knows the tension applied over the hold
  /// (Backend::appliedOverHold), the last row's F_ becomes that hold average. Rows already streamed
  /// by onRow() are not amended (the backends that stream do not know it).
  void holdEnded(Backend& backend) noexcept;

  [[nodiscard]] const Reading& reading() const noexcept { return reading_; }
  [[nodiscard]] const Command& command() const noexcept { return command_; }
  [[nodiscard]] const Applied& applied() const noexcept { return applied_; }
  [[nodiscard]] const control::ControlOutput& stackOutput() const noexcept { return out_; }

 private:
  ClosedLoop(const Model& model,
             const control::ControllerParams& params,
             const control::SetpointReference& reference,
             const LoopOptions& options,
             std::optional<control::ControlStack> stack,
             runlog::ColumnLayout layout);
  /// Resets controller and estimator state and the per-run buffers.
  void resetRun();
  /// The divergence watch: the model's validity domain, then the divergence bounds.
  [[nodiscard]] bool watch(double t, LoopResult& result) const noexcept;
  /// The divergence bound of coordinate k [rad or m].
  [[nodiscard]] double divergenceBound(int k) const noexcept;
  /// "diverged at t = …: <coordinate, value, bound>; state q = (…), q̇ = (…)" (allocates).
  [[nodiscard]] std::string divergenceMessage(double t, const LoopResult& result) const;

  const Model* model_;
  control::ControllerParams params_;
  control::SetpointReference reference_;
  LoopOptions options_;
  std::optional<control::ControlStack> stack_;
  runlog::ColumnLayout layout_;
  std::vector<std::string> column_names_;
  Data data_;
  control::ControllerState state_;
  control::ControlOutput out_;
  Reading reading_;
  Command command_;
  Applied applied_;
  VectorX tau_a_;
  std::uint8_t status_stack_{0};
  std::int64_t tick_index_{0};
  bool timed_{false};
  StageStatus status_backend_{StageStatus::kOk};
  runlog::Table log_;
};

}  // namespace softshape::loop
