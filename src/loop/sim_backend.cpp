#include "softshape/loop/sim_backend.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/validity.hpp"

namespace softshape::loop {
namespace {

/// Seed of IMU i's model: a fixed odd multiple apart, so no two IMUs share a stream.
std::uint64_t imuSeed(std::uint64_t seed, std::size_t i) {
  return seed + 0x632BE59BD9B4E019ULL * (static_cast<std::uint64_t>(i) + 1);
}

const char* advanceName(sim::AdvanceStatus s) {
  switch (s) {
    case sim::AdvanceStatus::kOk:
      return "ok";
    case sim::AdvanceStatus::kTooManySteps:
      return "too many steps";
    case sim::AdvanceStatus::kStepTooSmall:
      return "step too small";
    case sim::AdvanceStatus::kNonFinite:
      return "non-finite state";
    case sim::AdvanceStatus::kSolverFailure:
      return "solver failure";
  }
  return "?";
}

}  // namespace

Expected<std::unique_ptr<SimBackend>> SimBackend::create(const Model& plant_model,
                                                         const SimBackendOptions& options) {
  const Index n = 2 * static_cast<Index>(plant_model.nq);
  if (options.initial_state.size() != 0 && options.initial_state.size() != n)
    return Error{fmt::format("initial state: {} values: expected {} (q and q̇ of robot '{}')",
                             options.initial_state.size(),
                             n,
                             plant_model.name)};
  if (options.initial_state.size() == n && !options.initial_state.allFinite())
    return Error{"initial state: expected finite values"};
  if (options.initial_state.size() == n) {
    const Index nq = plant_model.nq;
    if (Status st =
            checkState(plant_model, options.initial_state.head(nq), options.initial_state.tail(nq));
        !st)
      return Error{"initial state: " + st.message()};
  }
  if (!(options.imu.rate > 0.0)) return Error{"IMU model rate: expected > 0 Hz"};
  // Encoders are simulated only where tendons have motors; a robot without them runs the torque
  // path only (start() checks).
  TendonEncoderMap encoders;
  if (plant_model.numTendons() > 0) {
    auto e = TendonEncoderMap::create(plant_model);
    // Shaft angle 0 at the straight pose (the encoder's arbitrary zero).
    if (e && e->calibrate(VectorX::Zero(e->numMotors()))) encoders = std::move(*e);
  }
  return std::unique_ptr<SimBackend>(new SimBackend(plant_model, options, std::move(encoders)));
}

SimBackend::SimBackend(const Model& plant_model,
                       const SimBackendOptions& options,
                       TendonEncoderMap encoders)
    : model_(&plant_model),
      options_(options),
      plant_(plant_model, options.plant),
      integrator_(
          sim::makeIntegrator(options.integrator, plant_.stateSize(), options.integrator_options)),
      encoders_(std::move(encoders)),
      rng_(options.seed),
      data_(plant_model),
      input_(sim::Input::zero(plant_model)),
      x_(sim::State::Zero(plant_.stateSize())),
      applied_start_(VectorX::Zero(plant_model.numTendons())),
      applied_sum_(VectorX::Zero(plant_model.numTendons())),
      x_hold_start_(sim::State::Zero(plant_.stateSize())) {}

Status SimBackend::start(const Model& controller_model, ControlPath path) {
  if (controller_model.nq != model_->nq)
    return Error{fmt::format("the controller's robot has {} coordinates, the simulated one {}",
                             controller_model.nq,
                             model_->nq)};
  if (path == ControlPath::kStack) {
    if (encoders_.numMotors() != model_->numMotors() || model_->numMotors() == 0)
      return Error{"the stack path needs a motor on every tendon of robot '" + model_->name + "'"};
    if (controller_model.numMotors() != model_->numMotors() ||
        controller_model.numImus() != model_->numImus())
      return Error{"the controller's and the simulated robot's motors and IMUs differ"};
  }
  path_ = path;
  failure_.clear();
  rng_.seed(options_.seed);
  imus_.clear();
  for (std::size_t i = 0; i < model_->imus.size(); ++i)
    imus_.emplace_back(options_.imu, imuSeed(options_.seed, i));
  integrator_->reset();
  x_ = options_.initial_state.size() != 0 ? options_.initial_state
                                          : sim::State::Zero(plant_.stateSize());
  input_ = sim::Input::zero(*model_);
  plant_.setInput(input_);
  return Status::ok();
}

StageStatus SimBackend::read(double t, Reading& reading) noexcept {
  const int nq = model_->nq;
  reading.q = x_.head(nq);
  reading.qdot = x_.tail(nq);
  if (path_ == ControlPath::kTorque) {
    const StateNoise& s = options_.state_noise;
    for (int k = 0; k < nq; ++k) {
      const bool angle = model_->isAngle(k);
      const double s_q = angle ? s.angle_std : s.length_std;
      const double s_v = angle ? s.angle_rate_std : s.length_rate_std;
      reading.q_measured[k] = x_[k] + (s_q > 0.0 ? s_q * normal_(rng_) : 0.0);
      reading.qdot_measured[k] = x_[nq + k] + (s_v > 0.0 ? s_v * normal_(rng_) : 0.0);
    }
    return StageStatus::kOk;
  }
  reading.q_measured = reading.q;
  reading.qdot_measured = reading.qdot;
  if (!x_.allFinite()) return StageStatus::kOk;  // the loop's divergence watch stops the run
  SensorMeasurement& m = reading.sensors;
  const auto q = x_.head(nq);
  forwardKinematics(*model_, data_, q, x_.tail(nq));
  for (std::size_t i = 0; i < imus_.size(); ++i) {
    const ImuSite& imu = model_->imus[i];
    const Quaternion truth(data_.segment_tip[static_cast<std::size_t>(imu.segment)].linear() *
                           imu.mount.toRotationMatrix());
    const Quaternion& r = imus_[i].measure(t, truth);
    m.imu_quaternions.col(static_cast<Index>(i)) << r.w(), r.x(), r.y(), r.z();
    m.imu_time[static_cast<Index>(i)] = imus_[i].lastSampleTime();
  }
  encoders_.motorAnglesFromConfiguration(q, m.motor_angles);
  for (Index j = 0; j < m.motor_angles.size(); ++j)
    m.motor_angles[j] = encoder_.measure(m.motor_angles[j]);
  m.time = t;
  return StageStatus::kOk;
}

StageStatus SimBackend::write(double /*t*/, const Command& command, Applied& applied) noexcept {
  if (command.path == ControlPath::kStack) {
    input_.mode = sim::TensionCommand::kCurrent;
    input_.tau.setZero();
    bool current_at_limit = false;
    for (int k = 0; k < model_->numMotors(); ++k) {
      const MotorModel& motor = model_->motors[static_cast<std::size_t>(k)];
      const std::int32_t lsb = command.current_lsb[k];
      current_at_limit =
          current_at_limit || lsb >= motor.current_limit || lsb <= -motor.current_limit;
      input_.current_a[k] = currentLsbToDeviceCurrent(motor, lsb);
      applied.current_a[k] =
          currentLsbToDeviceCurrent(motor, deviceCurrentToLsb(motor, input_.current_a[k]));
    }
    if (current_at_limit) ++saturation_.current;
  } else {
    input_.mode = sim::TensionCommand::kTension;
    input_.tension.setZero();
    input_.tau = command.tau;
    applied.current_a.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  plant_.setInput(input_);
  if (plant_.torqueLimitedTendons() > 0) ++saturation_.tension;
  // What the plant applies, not the held demand, which the torque–speed line lowers while a tendon
  // retracts (docs/log-format.md): here the held tension (stall cap included) through the line at
  // the tendon speeds of x(t) (Plant::generalizedForce → availableTension); appliedOverHold()
  // turns it into the hold's average once the hold has been integrated.
  if (x_.allFinite()) {
    (void)plant_.generalizedForce(x_);
    applied.tension = plant_.appliedTension();
    speed_bound_at_start_ = plant_.speedLimitedTendons() > 0;
  } else {
    applied.tension = plant_.heldTension();
  }
  applied_start_ = applied.tension;
  hold_end_known_ = false;
  return StageStatus::kOk;
}

bool SimBackend::appliedOverHold(Applied& applied) noexcept {
  if (!hold_end_known_ || applied.tension.size() != applied_start_.size()) return false;
  // plant_.appliedTension(): the end state's, from advance() (the same held input).
  applied.tension = applied_sum_;
  return true;
}

StageStatus SimBackend::advance(double t, double t_next) noexcept {
  sim::AdvanceStatus status = sim::AdvanceStatus::kSolverFailure;
  x_hold_start_ = x_;
  hold_end_known_ = false;
  // With the torque–speed line the applied tension varies over the hold while the line binds (it
  // follows the tendon speed): its average, logged as F_ (appliedOverHold), is then the composite
  // trapezoid over kSubHolds sub-intervals. A hold with no tendon on the line at either end holds
  // its demand: one piece (the trapezoid of its two ends). So the splitting costs only where the
  // line binds: a hold integrated whole that ends on the line is integrated again, split, from
  // its start (only a hold on the line in its middle alone is approximated).
  const bool line = plant_.options().speed_limit && input_.mode == sim::TensionCommand::kCurrent;
  const auto integrate = [&](int pieces) {
    applied_sum_ = 0.5 * applied_start_;
    sim::AdvanceStatus st = sim::AdvanceStatus::kSolverFailure;
    try {
      for (int p = 0; p < pieces; ++p) {
        const double a = t + (t_next - t) * p / pieces;
        const double b = p + 1 == pieces ? t_next : t + (t_next - t) * (p + 1) / pieces;
        st = integrator_->advance(plant_, x_, a, b, input_);
        if (st != sim::AdvanceStatus::kOk || !x_.allFinite()) break;
        (void)plant_.generalizedForce(x_);
        applied_sum_ += (p + 1 == pieces ? 0.5 : 1.0) * plant_.appliedTension();
      }
    } catch (...) {
      st = sim::AdvanceStatus::kSolverFailure;
    }
    return st;
  };
  int pieces = line && speed_bound_at_start_ ? kSubHolds : 1;
  status = integrate(pieces);
  if (status == sim::AdvanceStatus::kOk && pieces == 1 && line && x_.allFinite() &&
      plant_.speedLimitedTendons() > 0) {
    x_ = x_hold_start_;
    pieces = kSubHolds;
    status = integrate(pieces);
  }
  if (status == sim::AdvanceStatus::kOk) {
    if (x_.allFinite()) {
      (void)plant_.generalizedForce(x_);  // the tensions at the state the interval ends in
      if (plant_.options().speed_limit && plant_.speedLimitedTendons() > 0) ++saturation_.speed;
      hold_end_known_ = true;
      applied_sum_ /= pieces;
    }
    return StageStatus::kOk;
  }
  try {
    const int nq = model_->nq;
    failure_ = fmt::format(
        "integrator failure ({}) in the hold from t = {:.3f} s; state at its start q = {}, q̇ = {}",
        advanceName(status),
        t,
        describeState(*model_, x_hold_start_.head(nq)),
        describeState(*model_, x_hold_start_.tail(nq)));
  } catch (...) {
    failure_.clear();
  }
  return StageStatus::kFailed;
}

}  // namespace softshape::loop
