#pragma once
// Zero-order-hold closed loop: from t = 0 to T, at every control instant t_k = k·period the user's
// onTick(t, x, u) sets the input, which is held while the integrator advances to t_{k+1}. Every
// tick is recorded into a preallocated log (t, q, q̇, commanded and applied tensions, currents,
// τ_ext, then the handler's extra columns). Deterministic: the plant and integrators use no
// randomness, sensor models are seeded by the caller.

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <span>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/version.hpp"
#include "softshape/runlog/table.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"

namespace softshape::sim {

/// The controller side of the loop.
class TickHandler {
 public:
  virtual ~TickHandler() = default;
  /// Called at every control instant t [s] with the true state x (the handler may pass it through
  /// sensor models); writes the input held until the next instant. Return false to stop the run.
  virtual bool onTick(double t, const State& x, Input& u) = 0;
  /// Names of extra log columns (asked once, before the run).
  [[nodiscard]] virtual std::vector<std::string> extraColumnNames() const { return {}; }
  /// Fills the extra columns of the current tick (called right after onTick).
  virtual void extraColumns(std::span<double> /*out*/) const {}
};

/// A TickHandler from a callable bool(double t, const State& x, Input& u).
class FunctionTickHandler final : public TickHandler {
 public:
  using Fn = std::function<bool(double, const State&, Input&)>;
  explicit FunctionTickHandler(Fn fn) : fn_(std::move(fn)) {}
  bool onTick(double t, const State& x, Input& u) override { return fn_(t, x, u); }

 private:
  Fn fn_;
};

/// Row-major table of ticks, preallocated for the whole run (the run-log table).
using TickLog = runlog::Table;

struct LoopOptions {
  double duration{10.0};        ///< T [s]
  double control_period{0.01};  ///< hold interval [s]
};

enum class [[nodiscard]] LoopStatus{kCompleted, kStoppedByHandler, kIntegratorFailure};

struct LoopResult {
  LoopStatus status{LoopStatus::kCompleted};
  AdvanceStatus advance_status{AdvanceStatus::kOk};  ///< of the failing advance, if any
  double end_time{0.0};                              ///< time of the last logged tick [s]
  int ticks{0};                                      ///< logged ticks
};

/// The loop; plant and integrator must outlive it.
class ZeroOrderHoldLoop {
 public:
  ZeroOrderHoldLoop(Plant& plant, Integrator& integrator, LoopOptions options = {});

  /// Runs from x0 at t = 0 to T: ticks k = 0 … N (N = round(T / period)); after tick k < N the
  /// input is held over [t_k, t_{k+1}]. The log is rebuilt (allocated once) at each run.
  LoopResult run(const State& x0, TickHandler& handler);
  LoopResult run(const State& x0, const FunctionTickHandler::Fn& on_tick);

  [[nodiscard]] const TickLog& log() const noexcept { return log_; }
  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const LoopOptions& options() const noexcept { return options_; }

 private:
  void record(int row, double t, const Input& u, const TickHandler& handler);

  Plant* plant_;
  Integrator* integrator_;
  LoopOptions options_;
  TickLog log_;
  State x_;
  int num_extra_{0};
};

/// Run metadata of a simulation log (docs/log-format.md lists the standard keys).
struct LogMetadata {
  std::string robot;
  std::string integrator;
  std::uint64_t seed{0};  ///< must be <= 2^53 - 1 (runlog::kMaxSeed) for the path writer
  std::string version{softshape::version()};  ///< the project version (core/version.hpp)
  std::string extra_json;  ///< optional JSON object whose members are merged in (e.g. gains)
};

/// The loop's log in the standard run-log vocabulary (runlog/columns.hpp): t, q_, qd_ from the
/// true state, q_est_ from "est.<coord>" and ref_ from "ref.<coord>" columns when the handler
/// logged them, tau_ the commanded generalised force ("tau_a.<coord>" when logged, else the
/// τ input), F_cmd_ and F_ per tendon, i_cmd_ per motor (current mode); NaN where the simulation
/// has no value. The handler's other extra columns follow, sanitised.
[[nodiscard]] Expected<TickLog> standardLog(const Model& model, const TickLog& log);

/// Writes `path` + `path`.json with runlog::writeLog (atomic, checked): the columns of
/// standardLog(model, log) and the metadata (robot, integrator, seed, version, then the members
/// of extra_json; "backend": "sim" unless extra_json says otherwise).
[[nodiscard]] Status writeLogCsv(const std::string& path,
                                 const Model& model,
                                 const TickLog& log,
                                 const LogMetadata& meta);

/// Old format, kept for callers that still write to a stream: a "# {json}" first line, then the
/// log's columns as they are (runlog::writeCsv). runlog::readLog reads it; new code should use
/// the path overload above, which writes the standard format.
void writeLogCsv(std::ostream& out, const TickLog& log, const LogMetadata& meta);

}  // namespace softshape::sim
