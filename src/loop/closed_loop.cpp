#include "softshape/loop/closed_loop.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "softshape/core/assert.hpp"
#include "softshape/model/validity.hpp"

namespace softshape::loop {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

const char* toString(ControlPath path) noexcept {
  return path == ControlPath::kStack ? "stack" : "torque";
}

Expected<ControlPath> controlPathFromName(std::string_view name) {
  if (name == "torque") return ControlPath::kTorque;
  if (name == "stack") return ControlPath::kStack;
  return Error{fmt::format("path '{}': expected torque or stack", name)};
}

const char* toString(LoopStatus status) noexcept {
  switch (status) {
    case LoopStatus::kCompleted:
      return "completed";
    case LoopStatus::kDiverged:
      return "diverged";
    case LoopStatus::kBackendFailure:
      return "backend failure";
    case LoopStatus::kStopped:
      return "stopped by the backend";
  }
  return "?";
}

Expected<ClosedLoop> ClosedLoop::create(const Model& model,
                                        const control::ControllerParams& params,
                                        const control::SetpointReference& reference,
                                        const LoopOptions& options) {
  if (!(options.period > 0.0) || !std::isfinite(options.period))
    return Error{
        fmt::format("control period {} s: expected a finite period > 0 s", options.period)};
  if (!(options.duration >= 0.0) || !std::isfinite(options.duration))
    return Error{fmt::format("duration {} s: expected a finite duration >= 0 s", options.duration)};
  const double ticks = std::round(options.duration / options.period) + 1.0;
  if (!(ticks <= static_cast<double>(options.max_ticks)) ||
      ticks > static_cast<double>(std::numeric_limits<int>::max()))
    return Error{fmt::format(
        "duration {} s at a period of {} s is {:.0f} ticks: expected at most {} ticks (the run "
        "log holds every tick in memory)",
        options.duration,
        options.period,
        ticks,
        options.max_ticks)};
  if (!(options.divergence_angle > 0.0) || !(options.divergence_elongation_fraction > 0.0))
    return Error{"divergence bounds: expected an angle > 0 rad and an elongation fraction > 0"};
  auto layout = runlog::standardLayout(model);
  if (!layout) return layout.error();
  std::optional<control::ControlStack> stack;
  if (options.path == ControlPath::kStack) {
    control::ControlStackOptions stack_options = options.stack;
    stack_options.period = options.period;
    auto s = control::ControlStack::create(model, params, reference, stack_options);
    if (!s) return Error{"control stack: " + s.error().message};
    stack.emplace(std::move(*s));
  }
  return ClosedLoop(model, params, reference, options, std::move(stack), std::move(*layout));
}

ClosedLoop::ClosedLoop(const Model& model,
                       const control::ControllerParams& params,
                       const control::SetpointReference& reference,
                       const LoopOptions& options,
                       std::optional<control::ControlStack> stack,
                       runlog::ColumnLayout layout)
    : model_(&model),
      params_(params),
      reference_(reference),
      options_(options),
      stack_(std::move(stack)),
      layout_(std::move(layout)),
      column_names_(runlog::columnNames(model)),
      data_(model),
      state_(model),
      tau_a_(VectorX::Zero(model.numActuated())) {
  const int nq = model.nq;
  reading_.sensors = SensorMeasurement(model);
  reading_.q = VectorX::Zero(nq);
  reading_.qdot = VectorX::Zero(nq);
  reading_.q_measured = VectorX::Zero(nq);
  reading_.qdot_measured = VectorX::Zero(nq);
  reading_.current_a = VectorX::Constant(model.numMotors(), kNaN);
  command_.path = options_.path;
  command_.current_lsb = Eigen::VectorXi::Zero(model.numMotors());
  command_.tau = VectorX::Zero(nq);
  applied_.tension = VectorX::Constant(model.numTendons(), kNaN);
  applied_.current_a = VectorX::Constant(model.numMotors(), kNaN);
  if (stack_) out_ = stack_->makeOutput();
}

std::int64_t ClosedLoop::numTicks() const noexcept {
  return static_cast<std::int64_t>(std::llround(options_.duration / options_.period)) + 1;
}

void ClosedLoop::resetRun() {
  state_.reset();
  if (stack_) stack_->reset();
  tau_a_.setZero();
  command_.current_lsb.setZero();
  command_.tau.setZero();
  applied_.tension.setConstant(kNaN);
  applied_.current_a.setConstant(kNaN);
  reading_.current_a.setConstant(kNaN);
  status_stack_ = 0;
  status_backend_ = StageStatus::kOk;
  tick_index_ = 0;
  log_ = runlog::Table{};
  log_.columns = column_names_;
}

bool ClosedLoop::watch(double t, LoopResult& result) const noexcept {
  const Model& m = *model_;
  // Devices know no true state: they report every coordinate as NaN (the estimate is all there
  // is). A state that is only partly NaN is a non-finite state.
  if (reading_.q.array().isNaN().all() && reading_.qdot.array().isNaN().all()) return true;
  const auto stop = [&](int k, double value) {
    result.diverged_coordinate = k;
    result.diverged_value = value;
    result.status = LoopStatus::kDiverged;
    result.end_time = t;
    return false;
  };
  // The model's validity domain first (docs/model.md §8): whatever the divergence bounds, a
  // non-finite state, a segment shorter than L0/10 (or not positive) or bent by more than a turn
  // stops the run.
  result.state_fault = findStateFault(m, reading_.q, reading_.qdot);
  if (!result.state_fault.ok())
    return stop(result.state_fault.coordinate, result.state_fault.value);
  for (int k = 0; k < m.nq; ++k) {
    if (std::abs(reading_.q[k]) > divergenceBound(k)) return stop(k, reading_.q[k]);
  }
  return true;
}

double ClosedLoop::divergenceBound(int k) const noexcept {
  const Model& m = *model_;
  if (m.isAngle(k)) return options_.divergence_angle;
  const auto segment = static_cast<std::size_t>(m.coordinate_segment[static_cast<std::size_t>(k)]);
  return options_.divergence_elongation_fraction * m.segments[segment].rest_length;
}

std::string ClosedLoop::divergenceMessage(double t, const LoopResult& result) const {
  const Model& m = *model_;
  const int k = result.diverged_coordinate;
  std::string what;
  if (!result.state_fault.ok()) {
    what = describeStateFault(m, result.state_fault);
  } else {
    const char* unit = m.isAngle(k) ? "rad" : "m";
    what = fmt::format("{} = {:.4g} {}: beyond the divergence bound |{}| <= {:.4g} {} (unstable)",
                       m.coordinateName(k),
                       result.diverged_value,
                       unit,
                       m.coordinateName(k),
                       divergenceBound(k),
                       unit);
  }
  return fmt::format("diverged at t = {:.3f} s: {}; state q = {}, q̇ = {}",
                     t,
                     what,
                     describeState(m, reading_.q),
                     describeState(m, reading_.qdot));
}

StageStatus ClosedLoop::read(Backend& backend, double t, LoopResult& result) noexcept {
  const StageStatus s = backend.read(t, reading_);
  status_backend_ = s;
  if (s == StageStatus::kFailed) return s;
  if (!watch(t, result)) return StageStatus::kFailed;
  if (!result.workspace_exit_time) {
    const Model& m = *model_;
    const WorkspaceLimits& lim = m.limits;
    for (const SegmentModel& seg : m.segments) {
      const int ix = seg.q_index[0];
      const int iy = seg.q_index[1];
      const int il = seg.q_index[2];
      const double dx = ix >= 0 ? reading_.q[ix] : 0.0;
      const double dy = iy >= 0 ? reading_.q[iy] : 0.0;
      if (std::hypot(dx, dy) > lim.max_bending) {
        result.workspace_exit_time = t;
        result.workspace_exit_coordinate = ix >= 0 ? ix : iy;
        break;
      }
      if (il >= 0 && (reading_.q[il] < lim.min_elongation || reading_.q[il] > lim.max_elongation)) {
        result.workspace_exit_time = t;
        result.workspace_exit_coordinate = il;
        break;
      }
    }
  }
  return s;
}

void ClosedLoop::update(double t, LoopResult& result) noexcept {
  const Model& m = *model_;
  if (options_.path == ControlPath::kStack) {
    reading_.sensors.time = t;
    const control::TickStatus ts = stack_->tick(reading_.sensors, out_);
    status_stack_ = static_cast<std::uint8_t>(ts);
    if (ts == control::TickStatus::kUnusable) ++result.unusable_ticks;
    if (ts == control::TickStatus::kDegraded) ++result.degraded_ticks;
    command_.current_lsb = out_.current_lsb;
    command_.tau.setZero();
    control::scatterActuated(m, out_.tau_a, command_.tau);
    command_.tensions = out_.tensions;
    command_.q_estimate = out_.q;
    command_.stack_status = status_stack_;
    return;
  }
  const control::ControlStatus cs = control::compute(m,
                                                     data_,
                                                     params_,
                                                     state_,
                                                     reading_.q_measured,
                                                     reading_.qdot_measured,
                                                     reference_.actuatedAt(t),
                                                     options_.period,
                                                     tau_a_);
  status_stack_ = static_cast<std::uint8_t>(cs);
  if (!control::isUsable(cs)) {
    ++result.unusable_ticks;
    tau_a_.setZero();
  }
  command_.tau.setZero();
  control::scatterActuated(m, tau_a_, command_.tau);
}

StageStatus ClosedLoop::write(Backend& backend, double t) noexcept {
  const StageStatus s = backend.write(t, command_, applied_);
  if (s != StageStatus::kOk) status_backend_ = s;
  return s;
}

void ClosedLoop::record(Backend& backend, double t, double io_s, double compute_s) noexcept {
  const Model& m = *model_;
  if (!options_.keep_log) log_.clearRows();
  const std::span<double> row = log_.appendRow();
  const runlog::ColumnLayout& c = layout_;
  const auto put = [&row](int col, double v) {
    if (col >= 0) row[static_cast<std::size_t>(col)] = v;
  };
  put(c.t, t);
  const bool stack = options_.path == ControlPath::kStack;
  const VectorX& q_bar = reference_.full(reference_.indexAt(t));
  for (int k = 0; k < m.nq; ++k) {
    const auto i = static_cast<std::size_t>(k);
    // The backend's best knowledge of the state: on devices (no true state) the estimate.
    const bool known = !std::isnan(reading_.q[k]);
    put(c.q[i], known || !stack ? reading_.q[k] : out_.q[k]);
    put(c.qd[i], known || !stack ? reading_.qdot[k] : out_.qdot[k]);
    put(c.q_est[i], stack ? out_.q[k] : reading_.q_measured[k]);
    put(c.qd_est[i], stack ? out_.qdot[k] : reading_.qdot_measured[k]);
    put(c.ref[i], q_bar[k]);
    put(c.tau[i], command_.tau[k]);
  }
  for (int j = 0; j < m.numTendons(); ++j) {
    const auto i = static_cast<std::size_t>(j);
    put(c.f_cmd[i], stack ? out_.tensions[j] : kNaN);
    put(c.f[i], applied_.tension[j]);
  }
  for (int k = 0; k < m.numMotors(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    put(c.i_cmd[i],
        stack ? static_cast<double>(command_.current_lsb[k]) *
                    m.motors[static_cast<std::size_t>(k)].current_unit
              : kNaN);
    const double measured = reading_.current_a[k];
    put(c.i[i], std::isnan(measured) ? applied_.current_a[k] : measured);
  }
  put(c.status_stack, static_cast<double>(status_stack_));
  put(c.status_backend, static_cast<double>(status_backend_));
  put(c.tick_io_s, io_s);
  put(c.tick_compute_s, compute_s);
  const std::size_t standard = column_names_.size();
  if (row.size() > standard) backend.extraColumns(row.subspan(standard));
  backend.onRow(row);
}

void ClosedLoop::holdEnded(Backend& backend) noexcept {
  if (log_.rows <= 0 || !backend.appliedOverHold(applied_)) return;
  const std::span<double> row = log_.row(log_.rows - 1);
  for (int j = 0; j < model_->numTendons(); ++j) {
    const int col = layout_.f[static_cast<std::size_t>(j)];
    if (col >= 0 && j < applied_.tension.size())
      row[static_cast<std::size_t>(col)] = applied_.tension[j];
  }
}

Status ClosedLoop::begin(Backend& backend) {
  resetRun();
  if (Status st = backend.start(*model_, options_.path); !st)
    return Error{std::string(backend.name()) + " backend: " + st.message()};
  for (std::string& name : backend.extraColumnNames()) log_.columns.push_back(std::move(name));
  log_.reserve(options_.keep_log ? static_cast<int>(numTicks()) : 1);
  timed_ = backend.realTime();
  return Status::ok();
}

void ClosedLoop::end(Backend& backend) noexcept {
  backend.stop();
}

StageStatus ClosedLoop::tick(Backend& backend, double t, LoopResult& result) noexcept {
  using SteadyTime = std::chrono::steady_clock::time_point;
  const auto now = [this]() { return timed_ ? std::chrono::steady_clock::now() : SteadyTime{}; };
  const auto finish = [&](StageStatus s) {
    result.ticks = tick_index_ + 1;
    result.end_time = t;
    ++tick_index_;
    return s;
  };
  if (options_.keep_log && log_.rows >= log_.capacityRows()) {
    result.status = LoopStatus::kBackendFailure;
    result.message = "the run log is full (a longer run than its duration)";
    return StageStatus::kFailed;
  }
  const SteadyTime t0 = now();
  const StageStatus rs = read(backend, t, result);
  if (rs == StageStatus::kFailed || rs == StageStatus::kStopped) {
    if (result.status == LoopStatus::kDiverged) {
      result.message = divergenceMessage(t, result);
    } else {
      result.status =
          rs == StageStatus::kStopped ? LoopStatus::kStopped : LoopStatus::kBackendFailure;
      result.message = backend.failureMessage();
    }
    record(backend, t, kNaN, kNaN);
    return finish(StageStatus::kFailed);
  }
  if (tick_index_ == 0 && stack_) {
    if (Status st = backend.calibrate(stack_->estimator(), reading_); !st) {
      result.status = LoopStatus::kBackendFailure;
      result.message = "calibration: " + st.message();
      return finish(StageStatus::kFailed);
    }
  }
  const SteadyTime t1 = now();
  update(t, result);
  const SteadyTime t2 = now();
  const StageStatus ws = write(backend, t);
  const SteadyTime t3 = now();
  record(
      backend, t, timed_ ? seconds((t1 - t0) + (t3 - t2)) : kNaN, timed_ ? seconds(t2 - t1) : kNaN);
  if (ws == StageStatus::kFailed || ws == StageStatus::kStopped) {
    result.status =
        ws == StageStatus::kStopped ? LoopStatus::kStopped : LoopStatus::kBackendFailure;
    result.message = backend.failureMessage();
    return finish(ws);
  }
  return finish(rs == StageStatus::kDegraded ? rs : ws);
}

LoopResult ClosedLoop::run(Backend& backend) {
  LoopResult result;
  if (Status st = begin(backend); !st) {
    result.status = LoopStatus::kBackendFailure;
    result.message = st.message();
    return result;
  }
  const std::int64_t n = numTicks();
  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * options_.period;
    const StageStatus s = tick(backend, t, result);
    if (s == StageStatus::kFailed || s == StageStatus::kStopped) break;
    if (k + 1 == n) break;
    const double t_next = static_cast<double>(k + 1) * options_.period;
    if (backend.advance(t, t_next) == StageStatus::kFailed) {
      result.status = LoopStatus::kBackendFailure;
      result.message = backend.failureMessage();
      break;
    }
    holdEnded(backend);
  }
  end(backend);
  return result;
}

}  // namespace softshape::loop
