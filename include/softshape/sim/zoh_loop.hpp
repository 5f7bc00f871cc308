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

#include "softshape/core/version.hpp"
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

/// Row-major table of ticks, preallocated for the whole run.
struct TickLog {
  std::vector<std::string> columns;
  std::vector<double> values;  ///< rows × columns.size()
  int rows{0};

  [[nodiscard]] int numColumns() const noexcept { return static_cast<int>(columns.size()); }
  [[nodiscard]] std::span<const double> row(int i) const noexcept {
    const auto nc = columns.size();
    return {values.data() + static_cast<std::size_t>(i) * nc, nc};
  }
  /// Index of a named column, −1 if absent.
  [[nodiscard]] int column(const std::string& name) const noexcept;
  /// Value at (row, column).
  [[nodiscard]] double at(int r, int c) const noexcept {
    return values[static_cast<std::size_t>(r) * columns.size() + static_cast<std::size_t>(c)];
  }
};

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

/// Metadata written as the CSV's first line: # {"robot":…,"integrator":…,"seed":…,"version":…}.
struct LogMetadata {
  std::string robot;
  std::string integrator;
  std::uint64_t seed{0};
  std::string version{softshape::version()};  ///< the project version (core/version.hpp)
  std::string extra_json;  ///< optional JSON object whose members are merged in (e.g. gains)
};

/// Writes the JSON header line, a header row of column names and one row per tick (%.17g, so
/// values round-trip exactly).
void writeLogCsv(std::ostream& out, const TickLog& log, const LogMetadata& meta);

}  // namespace softshape::sim
