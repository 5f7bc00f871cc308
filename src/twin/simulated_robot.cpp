#include "softshape/twin/simulated_robot.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "softshape/core/assert.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/sim/sensors.hpp"

namespace softshape::twin {

namespace {
constexpr double kVelocityStep = 1e-6;  // [s] step of the directional derivative dθ/dq · q̇
}

SimulatedRobot::SimulatedRobot(const Model& model, SimulatedRobotOptions options)
    : model_(&model),
      options_(std::move(options)),
      plant_(model, options_.plant),
      integrator_(sim::makeIntegrator(options_.integrator, plant_.stateSize())),
      encoders_(TendonEncoderMap::create(model).value()),
      data_(model) {
  const int nq = model.nq;
  const auto n_motors = static_cast<Index>(model.motors.size());
  if (n_motors == 0) throw SetupError("SimulatedRobot: robot '" + model.name + "' has no motors");
  if (!(options_.realtime_step_s > 0.0) || !std::isfinite(options_.realtime_step_s))
    throw SetupError("SimulatedRobot: realtime_step_s = " +
                     std::to_string(options_.realtime_step_s) + " s: expected > 0");
  if (options_.initial_state.size() == 0) {
    x_ = VectorX::Zero(2 * nq);
  } else if (options_.initial_state.size() != 2 * nq) {
    throw SetupError("SimulatedRobot: initial_state has " +
                     std::to_string(options_.initial_state.size()) + " entries: expected " +
                     std::to_string(2 * nq));
  } else {
    x_ = options_.initial_state;
  }
  x_next_ = x_;
  x_pub_ = x_;
  input_ = sim::Input::zero(model);
  input_.mode = sim::TensionCommand::kCurrent;
  command_plant_a_ = VectorX::Zero(n_motors);
  command_a_ = VectorX::Zero(n_motors);
  overflow_a_ = VectorX::Constant(n_motors, std::numeric_limits<double>::quiet_NaN());
  angles_work_ = VectorX::Zero(n_motors);
  rates_work_ = VectorX::Zero(n_motors);
  angles_ = VectorX::Zero(n_motors);
  angle_rates_ = VectorX::Zero(n_motors);
  scratch_q_ = VectorX::Zero(nq);
  scratch_angles_ = VectorX::Zero(n_motors);
  imu_work_.assign(model.imus.size(), Quaternion::Identity());
  imu_world_.assign(model.imus.size(), Quaternion::Identity());
  imu_rate_work_.assign(model.imus.size(), Vector3::Zero());
  imu_rate_.assign(model.imus.size(), Vector3::Zero());
  plant_.setInput(input_);
  publish();
}

SimulatedRobot::~SimulatedRobot() {
  stopRealTime();
}

std::size_t SimulatedRobot::motorCount() const noexcept {
  return static_cast<std::size_t>(command_a_.size());
}

std::size_t SimulatedRobot::imuCount() const noexcept {
  return imu_world_.size();
}

void SimulatedRobot::setCommandedCurrent(std::size_t motor, double current_a) noexcept {
  if (motor >= motorCount()) return;
  const auto k = static_cast<Index>(motor);
  const double a = std::isfinite(current_a) ? current_a : 0.0;
  if (realtime_.load(std::memory_order_acquire)) {
    // Queued with its time; the integration thread applies it at that time.
    const std::lock_guard out(out_mutex_);
    command_a_[k] = a;
    if (queue_size_ < queue_.size()) {
      queue_[queue_size_++] = QueuedCommand{clockTime(), motor, a};
    } else {
      overflow_a_[k] = a;
      ++late_commands_;
    }
    return;
  }
  const std::lock_guard step(step_mutex_);
  applyCommand(motor, a);
  const std::lock_guard out(out_mutex_);
  command_a_[k] = a;
}

void SimulatedRobot::applyCommand(std::size_t motor, double current_a) noexcept {
  command_plant_a_[static_cast<Index>(motor)] = current_a;
  // Device currents per motor; the plant's motor model applies direction and quantisation.
  input_.current_a = command_plant_a_;
  plant_.setInput(input_);
}

void SimulatedRobot::advanceTo(double t_s) noexcept {
  if (options_.lockstep || realtime_.load(std::memory_order_acquire)) return;
  const std::lock_guard step(step_mutex_);
  integrateTo(t_s);
  publish();
}

void SimulatedRobot::stepTo(double t_s) noexcept {
  const std::lock_guard step(step_mutex_);
  integrateTo(t_s);
  publish();
}

void SimulatedRobot::setFrozen(bool frozen) noexcept {
  frozen_.store(frozen);
}

void SimulatedRobot::startRealTime(Clock& clock, std::function<void()> on_thread_start) {
  if (options_.lockstep)
    throw SetupError("SimulatedRobot: real-time integration asked of a lockstep robot");
  const std::lock_guard step(step_mutex_);
  if (realtime_.load()) throw SetupError("SimulatedRobot: real-time integration already started");
  clock_ = &clock;
  origin_ =
      clock.now() - std::chrono::duration_cast<Clock::Duration>(std::chrono::duration<double>(t_));
  stop_.store(false);
  realtime_.store(true, std::memory_order_release);
  thread_ = std::thread(
      [this, hook = std::move(on_thread_start)]() mutable { realtimeThread(std::move(hook)); });
}

void SimulatedRobot::stopRealTime() noexcept {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  realtime_.store(false, std::memory_order_release);
}

double SimulatedRobot::clockTime() const noexcept {
  return std::chrono::duration<double>(clock_->now() - origin_).count();
}

void SimulatedRobot::realtimeThread(std::function<void()> on_thread_start) noexcept {
  if (on_thread_start) on_thread_start();
  const auto slice = std::chrono::duration_cast<Clock::Duration>(
      std::chrono::duration<double>(options_.realtime_step_s));
  // Set-up: the thread's copies of the queue (no allocation in the loop).
  std::array<QueuedCommand, kQueueCapacity> commands{};
  VectorX overflow = overflow_a_;
  Clock::TimePoint next = clock_->now();
  while (!stop_.load(std::memory_order_relaxed)) {
    std::size_t n = 0;
    double target = 0.0;
    {
      const std::lock_guard out(out_mutex_);
      n = queue_size_;
      std::copy_n(queue_.begin(), n, commands.begin());
      queue_size_ = 0;
      overflow = overflow_a_;
      overflow_a_.setConstant(std::numeric_limits<double>::quiet_NaN());
      target = clockTime();  // every command queued later is given at or after it
    }
    {
      const std::lock_guard step(step_mutex_);
      // Up to each command's time with the currents held before it, then the rest of the way; in
      // slices, publishing after each, so readers see progress while the thread catches up.
      const auto catchUp = [&](double t_end) {
        while (t_ < t_end && !stop_.load(std::memory_order_relaxed)) {
          integrateTo(std::min(t_end, t_ + options_.realtime_step_s));
          publish();
        }
      };
      for (std::size_t i = 0; i < n; ++i) {
        catchUp(commands[i].t_s);
        applyCommand(commands[i].motor, commands[i].current_a);
      }
      for (Index k = 0; k < overflow.size(); ++k) {
        if (std::isfinite(overflow[k])) applyCommand(static_cast<std::size_t>(k), overflow[k]);
      }
      catchUp(target);
    }
    next += slice;
    const Clock::TimePoint now = clock_->now();
    if (next < now) next = now;  // behind: integrate again at once, no backlog of wake-ups
    clock_->sleepUntil(next);
  }
}

void SimulatedRobot::integrateTo(double t_s) noexcept {
  if (!(t_s > t_)) return;
  if (frozen_.load()) {
    t_ = t_s;
    return;
  }
  x_next_ = x_;
  sim::AdvanceStatus status = sim::AdvanceStatus::kOk;
  try {
    status = integrator_->advance(plant_, x_next_, t_, t_s, input_);
  } catch (...) {
    status = sim::AdvanceStatus::kSolverFailure;
  }
  if (status == sim::AdvanceStatus::kOk && x_next_.allFinite()) {
    x_ = x_next_;
  } else {
    failures_.fetch_add(1);
    integrator_->reset();
  }
  t_ = t_s;
}

void SimulatedRobot::publish() noexcept {
  const int nq = model_->nq;
  const auto q = x_.head(nq);
  const auto v = x_.tail(nq);
  encoders_.motorAnglesFromConfiguration(q, angles_work_);
  scratch_q_ = q + kVelocityStep * v;
  encoders_.motorAnglesFromConfiguration(scratch_q_, scratch_angles_);
  rates_work_ = (scratch_angles_ - angles_work_) / kVelocityStep;
  angles_work_.array() += options_.motor_zero_angle;
  const auto& imus = model_->imus;
  for (std::size_t k = 0; k < imus.size(); ++k) {
    const Quaternion tip = sim::segmentTipOrientation(*model_, data_, q, imus[k].segment);
    imu_work_[k] = (tip * imus[k].mount).normalized();
    // World angular velocity of the sensor: the rotation from R(q) to R(q + ε q̇), over ε.
    const Quaternion ahead =
        (sim::segmentTipOrientation(*model_, data_, scratch_q_, imus[k].segment) * imus[k].mount)
            .normalized();
    const Eigen::AngleAxisd turn(ahead * imu_work_[k].conjugate());
    imu_rate_work_[k] = turn.axis() * (turn.angle() / kVelocityStep);
  }
  const std::lock_guard out(out_mutex_);
  x_pub_ = x_;
  angles_ = angles_work_;
  angle_rates_ = rates_work_;
  std::copy(imu_work_.begin(), imu_work_.end(), imu_world_.begin());
  std::copy(imu_rate_work_.begin(), imu_rate_work_.end(), imu_rate_.begin());
  t_pub_ = t_;
}

double SimulatedRobot::readAheadLocked() const noexcept {
  if (!realtime_.load(std::memory_order_acquire)) return 0.0;
  // From the published state to the read, to first order; a thread that has fallen further behind
  // than two slices answers its last state as it is (stale) rather than extrapolate far.
  const double ahead = clockTime() - t_pub_;
  return ahead > 0.0 && ahead <= 2.0 * options_.realtime_step_s ? ahead : 0.0;
}

hw::MotorSample SimulatedRobot::motorSample(std::size_t motor) const noexcept {
  const std::lock_guard lock(out_mutex_);
  hw::MotorSample s;
  if (motor >= motorCount()) return s;
  const auto k = static_cast<Index>(motor);
  s.angle_rad = angles_[k] + angle_rates_[k] * readAheadLocked();
  s.velocity_rad_s = angle_rates_[k];
  const auto& d = model_->motors[motor];
  const double limit = d.current_unit * static_cast<double>(d.current_limit);
  s.current_a = std::clamp(command_a_[k], -limit, limit);
  return s;
}

Quaternion SimulatedRobot::imuOrientation(std::size_t imu) const noexcept {
  const std::lock_guard lock(out_mutex_);
  if (imu >= imu_world_.size()) return Quaternion::Identity();
  const Vector3 turn = imu_rate_[imu] * readAheadLocked();
  const double angle = turn.norm();
  if (angle == 0.0) return imu_world_[imu];
  return (Quaternion(Eigen::AngleAxisd(angle, turn / angle)) * imu_world_[imu]).normalized();
}

double SimulatedRobot::time() const noexcept {
  const std::lock_guard lock(out_mutex_);
  return t_pub_;
}

VectorX SimulatedRobot::state() const {
  const std::lock_guard lock(out_mutex_);
  return x_pub_;
}

VectorX SimulatedRobot::configuration() const {
  const std::lock_guard lock(out_mutex_);
  return x_pub_.head(model_->nq);
}

long SimulatedRobot::integrationFailures() const noexcept {
  return failures_.load();
}

long SimulatedRobot::lateCommands() const noexcept {
  const std::lock_guard lock(out_mutex_);
  return late_commands_;
}

}  // namespace softshape::twin
