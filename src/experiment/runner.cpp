// Campaign runner: cases → closed-loop runs on the simulated robot → metrics.
#include "softshape/experiment/runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "softshape/control/control_stack.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/sensors.hpp"

namespace softshape::experiment {
namespace {

std::string formatGoal(const VectorX& goal) {
  std::string s = "(";
  for (Index i = 0; i < goal.size(); ++i) {
    if (i > 0) s += ", ";
    s += fmt::format("{:g}", goal[i]);
  }
  return s + ")";
}

/// What both control paths share: the divergence watch over the true state, the count of ticks
/// with an unusable controller output, and the reference and τ_a log columns.
class WatchedHandler : public sim::TickHandler {
 public:
  /// How the run went, as far as the handler saw it.
  struct Outcome {
    bool diverged{false};
    double diverged_time{0.0};
    int diverged_coordinate{0};
    double diverged_value{0.0};
    long unusable_ticks{0};
  };
  [[nodiscard]] const Outcome& outcome() const { return outcome_; }

 protected:
  WatchedHandler(const Model& model, const ExperimentSpec& spec) : model_(model), spec_(spec) {}

  [[nodiscard]] bool isAngle(int k) const { return model_.isAngle(k); }

  /// Takes the tick time; false (and the divergence recorded) when a coordinate or rate of `x` is
  /// not finite or a coordinate leaves its bound: divergence_angle for angles, half the segment's
  /// rest length for elongations.
  bool startTick(double t, const sim::State& x) {
    const int nq = model_.nq;
    t_ = t;
    for (int k = 0; k < nq; ++k) {
      const double bound =
          isAngle(k) ? spec_.divergence_angle
                     : 0.5 * model_
                                 .segments[static_cast<std::size_t>(
                                     model_.coordinate_segment[static_cast<std::size_t>(k)])]
                                 .rest_length;
      if (!std::isfinite(x[k]) || !std::isfinite(x[nq + k]) || std::abs(x[k]) > bound) {
        outcome_.diverged = true;
        outcome_.diverged_time = t;
        outcome_.diverged_coordinate = k;
        outcome_.diverged_value = x[k];
        return false;
      }
    }
    return true;
  }

  void countUnusableTick() { ++outcome_.unusable_ticks; }

  /// "ref.<q_k>" for every coordinate, then "tau_a.<q_a>" for every actuated one.
  [[nodiscard]] std::vector<std::string> referenceColumnNames() const {
    std::vector<std::string> names;
    for (int k = 0; k < model_.nq; ++k) names.push_back("ref." + model_.coordinateName(k));
    for (int i = 0; i < model_.numActuated(); ++i)
      names.push_back("tau_a." +
                      model_.coordinateName(model_.actuated_indices[static_cast<std::size_t>(i)]));
    return names;
  }
  /// The values of referenceColumnNames() at the last tick; returns how many were written.
  std::size_t referenceColumns(std::span<double> out,
                               const control::SetpointReference& reference,
                               const VectorX& tau_a) const {
    const VectorX& q_bar = reference.full(reference.indexAt(t_));
    std::size_t c = 0;
    for (int k = 0; k < model_.nq; ++k) out[c++] = q_bar[k];
    for (int i = 0; i < model_.numActuated(); ++i) out[c++] = tau_a[i];
    return c;
  }

  const Model& model_;
  const ExperimentSpec& spec_;

 private:
  Outcome outcome_;
  double t_{0.0};
};

/// The controller side of a case: noisy measurement → control law → generalised force on q_a.
class CaseHandler final : public WatchedHandler {
 public:
  CaseHandler(const Model& model,
              const ExperimentSpec& spec,
              const control::ControllerParams& params,
              const control::SetpointReference& reference,
              std::uint64_t seed)
      : WatchedHandler(model, spec),
        params_(params),
        reference_(reference),
        data_(model),
        state_(model),
        rng_(seed),
        q_(model.nq),
        v_(model.nq),
        tau_a_(VectorX::Zero(model.numActuated())),
        dt_(1.0 / spec.control_rate) {}

  bool onTick(double t, const sim::State& x, sim::Input& u) override {
    if (!startTick(t, x)) return false;
    const int nq = model_.nq;
    for (int k = 0; k < nq; ++k) {
      const bool angle = isAngle(k);
      const double s_q = angle ? spec_.noise.angle_std : spec_.noise.length_std;
      const double s_v = angle ? spec_.noise.angle_rate_std : spec_.noise.length_rate_std;
      q_[k] = x[k] + (s_q > 0.0 ? s_q * normal_(rng_) : 0.0);
      v_[k] = x[nq + k] + (s_v > 0.0 ? s_v * normal_(rng_) : 0.0);
    }
    const auto status = control::compute(
        model_, data_, params_, state_, q_, v_, reference_.actuatedAt(t), dt_, tau_a_);
    if (!control::isUsable(status)) {
      countUnusableTick();
      tau_a_.setZero();
    }
    if (u.tau.size() != nq) u.tau = VectorX::Zero(nq);
    control::scatterActuated(model_, tau_a_, u.tau);
    return true;
  }

  [[nodiscard]] std::vector<std::string> extraColumnNames() const override {
    return referenceColumnNames();
  }
  void extraColumns(std::span<double> out) const override {
    (void)referenceColumns(out, reference_, tau_a_);
  }

 private:
  const control::ControllerParams& params_;
  const control::SetpointReference& reference_;
  Data data_;
  control::ControllerState state_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  VectorX q_, v_, tau_a_;
  double dt_;
};

/// The ControlStack path: simulated sensors → ControlStack::tick → motor currents.
class StackHandler final : public WatchedHandler {
 public:
  StackHandler(const Model& model,
               const ExperimentSpec& spec,
               control::ControlStack& stack,
               std::uint64_t seed)
      : WatchedHandler(model, spec),
        stack_(stack),
        data_(model),
        measurement_(stack.makeMeasurement()),
        out_(stack.makeOutput()) {
    for (std::size_t i = 0; i < model.imus.size(); ++i) {
      sim::ImuModelOptions o;
      o.noise_std = spec.noise.angle_std;
      o.bias_std = 0.0;
      o.drift_std = 0.0;
      o.rate = spec.control_rate;
      imus_.emplace_back(o, seed + 0x632BE59BD9B4E019ull * (i + 1));
    }
  }

  bool onTick(double t, const sim::State& x, sim::Input& u) override {
    if (!startTick(t, x)) return false;
    const auto q = x.head(model_.nq);
    forwardKinematics(model_, data_, q);
    for (std::size_t i = 0; i < imus_.size(); ++i) {
      const auto& imu = model_.imus[i];
      const Quaternion truth(data_.segment_tip[static_cast<std::size_t>(imu.segment)].linear() *
                             imu.mount.toRotationMatrix());
      const Quaternion& m = imus_[i].measure(t, truth);
      measurement_.imu_quaternions.col(static_cast<Index>(i)) << m.w(), m.x(), m.y(), m.z();
      measurement_.imu_time[static_cast<Index>(i)] = t;
    }
    stack_.estimator().encoders().motorAnglesFromConfiguration(q, measurement_.motor_angles);
    for (Index j = 0; j < measurement_.motor_angles.size(); ++j)
      measurement_.motor_angles[j] = encoder_.measure(measurement_.motor_angles[j]);
    measurement_.time = t;
    if (stack_.tick(measurement_, out_) == control::TickStatus::kUnusable) countUnusableTick();
    u.mode = sim::TensionCommand::kCurrent;
    if (u.current_a.size() != model_.numMotors()) u.current_a = VectorX::Zero(model_.numMotors());
    for (int k = 0; k < model_.numMotors(); ++k)
      u.current_a[k] = currentLsbToDeviceCurrent(model_.motors[static_cast<std::size_t>(k)],
                                                 out_.current_lsb[k]);
    return true;
  }

  /// referenceColumnNames(), then "est.<q_k>" (the estimator's configuration).
  [[nodiscard]] std::vector<std::string> extraColumnNames() const override {
    std::vector<std::string> names = referenceColumnNames();
    for (int k = 0; k < model_.nq; ++k) names.push_back("est." + model_.coordinateName(k));
    return names;
  }
  void extraColumns(std::span<double> out) const override {
    std::size_t c = referenceColumns(out, stack_.reference(), out_.tau_a);
    for (int k = 0; k < model_.nq; ++k) out[c++] = out_.q[k];
  }

 private:
  control::ControlStack& stack_;
  Data data_;
  SensorMeasurement measurement_;
  control::ControlOutput out_;
  std::vector<sim::ImuModel> imus_;
  sim::EncoderModel encoder_{};
};

Expected<sim::IntegratorKind> integratorKind(const std::string& name) {
  if (const auto kind = sim::integratorFromName(name)) return *kind;
  return Error{"integrator '" + name + "': expected " + std::string(sim::integratorNameList())};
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

void computeMetrics(const Model& model, const ExperimentSpec& spec, CaseResult& r) {
  const sim::TickLog& log = r.log;
  if (log.rows < 2) {
    r.status = CaseStatus::kSetupError;
    r.message = "run too short for metrics";
    return;
  }
  std::vector<double> times(static_cast<std::size_t>(log.rows));
  MatrixX values(log.rows, model.nq);
  for (int i = 0; i < log.rows; ++i) times[static_cast<std::size_t>(i)] = log.at(i, 0);
  for (int k = 0; k < model.nq; ++k) {
    const int col = log.column(model.coordinateName(k));
    for (int i = 0; i < log.rows; ++i) values(i, k) = log.at(i, col >= 0 ? col : 1 + k);
  }
  std::vector<StepResponseOptions> options(static_cast<std::size_t>(model.nq));
  for (int k = 0; k < model.nq; ++k) {
    auto& o = options[static_cast<std::size_t>(k)];
    const bool angle = model.isAngle(k);
    o.band_fraction = spec.metrics.band_fraction;
    o.band_floor = angle ? spec.metrics.angle_floor : spec.metrics.length_floor;
    o.zero_step_threshold = std::max(o.band_floor, 1e-12);
    o.steady_state_fraction = spec.metrics.steady_state_fraction;
    o.settling_reference = spec.metrics.settle_at_target ? SettlingReference::kTarget
                                                         : SettlingReference::kSteadyState;
    o.no_overshoot_peak = spec.metrics.peak_is_settling ? NoOvershootPeak::kSettlingTime
                                                        : NoOvershootPeak::kMaximumApproach;
  }
  auto steps = computeSequenceMetrics(times, values, r.setpoints, options);
  if (!steps) {
    r.status = CaseStatus::kSetupError;
    r.message = "metrics: " + steps.error().message;
    return;
  }
  r.steps = std::move(*steps);
  for (const auto& step : r.steps) {
    std::vector<StepMetrics> per_segment;
    for (int s = 0; s < model.num_segments; ++s) {
      std::vector<StepMetrics> coords;
      for (int k = 0; k < model.nq; ++k) {
        if (model.coordinate_segment[static_cast<std::size_t>(k)] != s) continue;
        if (spec.metrics.coordinates == MetricCoordinates::kBending && !model.isAngle(k)) continue;
        coords.push_back(step.coordinates[static_cast<std::size_t>(k)]);
      }
      if (coords.empty()) {
        StepMetrics none;
        none.zero_step = true;
        per_segment.push_back(none);
        continue;
      }
      auto worst = combineWorst(coords);
      per_segment.push_back(worst ? *worst : coords.front());
    }
    r.segments.push_back(std::move(per_segment));
  }
}

void sampleSnapshots(const Model& model, const ExperimentSpec& spec, CaseResult& r) {
  if (spec.snapshot_times.empty() || r.log.rows == 0) return;
  Data data(model);
  VectorX q(model.nq);
  for (double t : spec.snapshot_times) {
    int best = 0;
    for (int i = 0; i < r.log.rows; ++i)
      if (std::abs(r.log.at(i, 0) - t) < std::abs(r.log.at(best, 0) - t)) best = i;
    for (int k = 0; k < model.nq; ++k) {
      const int col = r.log.column(model.coordinateName(k));
      q[k] = r.log.at(best, col >= 0 ? col : 1 + k);
    }
    forwardKinematics(model, data, q);
    r.backbones.push_back({r.log.at(best, 0), sampleBackbone(model, data, q, 20)});
  }
}

}  // namespace

std::uint64_t caseSeed(std::uint64_t campaign_seed, std::size_t index) noexcept {
  std::uint64_t z = campaign_seed + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(index) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

const char* toString(CaseStatus status) noexcept {
  switch (status) {
    case CaseStatus::kOk:
      return "ok";
    case CaseStatus::kSetupError:
      return "setup error";
    case CaseStatus::kIntegratorFailure:
      return "integrator failure";
    case CaseStatus::kDiverged:
      return "diverged";
  }
  return "?";
}

std::vector<CaseSpec> expandCases(const ExperimentSpec& spec) {
  std::vector<CaseSpec> cases;
  for (std::size_t ci = 0; ci < spec.controllers.size(); ++ci) {
    const std::size_t levels = spec.sweep.size();
    for (std::size_t li = 0; li < levels; ++li) {
      CaseSpec c;
      c.index = cases.size();
      c.controller_index = ci;
      c.level_index = li;
      c.controller = spec.controllers[ci];
      c.reference = spec.reference;
      switch (spec.sweep.kind) {
        case SweepKind::kNone:
          break;
        case SweepKind::kProportional:
        case SweepKind::kIntegral: {
          const double level = spec.sweep.levels[li];
          VectorX& gain =
              spec.sweep.kind == SweepKind::kProportional ? c.controller.kp : c.controller.ki;
          gain *= 1.0 + level;
          c.variation = fmt::format("{:+.0f} %", 100.0 * level);
          if (c.variation == "+0 %" || c.variation == "-0 %") c.variation = "0 %";
          c.variation_value = level;
          break;
        }
        case SweepKind::kGoal:
          c.reference.front().target = spec.sweep.goals[li];
          c.variation = formatGoal(spec.sweep.goals[li]);
          c.variation_value = static_cast<double>(li);
          break;
        case SweepKind::kExponent:
          c.controller.p = spec.sweep.p_values[li];
          c.variation = fmt::format("p={}", c.controller.p);
          c.variation_value = c.controller.p;
          break;
      }
      c.seed = caseSeed(spec.seed, c.index);
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

Model applyMismatch(const Model& model, const MismatchSpec& m) {
  Model plant = model;
  plant.stiffness *= m.stiffness_scale;
  plant.damping *= m.damping_scale;
  for (auto& s : plant.segments) {
    s.stiffness *= m.stiffness_scale;
    s.damping *= m.damping_scale;
    s.mass *= m.mass_scale;
    s.director_weight *= m.mass_scale;
  }
  for (auto& b : plant.bodies) {
    b.mass *= m.mass_scale;
    b.director_weights *= m.mass_scale;
  }
  return plant;
}

CaseResult runCase(const Model& model, const ExperimentSpec& spec, const CaseSpec& c) {
  CaseResult r;
  r.spec = c;
  const auto start = std::chrono::steady_clock::now();
  auto finish = [&]() {
    r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return std::move(r);
  };
  auto setupError = [&](const std::string& message) {
    r.status = CaseStatus::kSetupError;
    r.message = message;
    return finish();
  };
  try {
    // Controller.
    auto law = control::parseControlLaw(c.controller.law);
    if (!law) return setupError(law.error().message);
    control::ControllerConfig config;
    config.law = *law;
    config.kp = c.controller.kp;
    config.kd = c.controller.kd;
    config.ki = control::hasIntegral(*law) ? c.controller.ki : VectorX();
    config.p = c.controller.p;
    if (c.controller.deadband > 0.0) config.deadband = VectorX::Constant(1, c.controller.deadband);
    config.reset_integral_on_zero_crossing = c.controller.reset_integral;
    config.psatid_gravity_compensation = c.controller.gravity_compensation;
    auto params = control::makeControllerParams(model, config);
    if (!params)
      return setupError("controller " + c.controller.label + ": " + params.error().message);

    // Reference.
    std::vector<control::Setpoint> setpoints;
    for (std::size_t i = 0; i < c.reference.size(); ++i) {
      const double end = i + 1 < c.reference.size() ? c.reference[i + 1].time : spec.duration;
      setpoints.push_back({c.reference[i].target, std::max(end - c.reference[i].time, 1e-9)});
    }
    setpoints.back().hold_time = std::numeric_limits<double>::infinity();
    const auto space = spec.target_coordinates == TargetCoordinates::kPassive
                           ? control::TargetSpace::kPassive
                           : control::TargetSpace::kActuated;
    auto reference = control::SetpointReference::create(model, setpoints, space);
    if (!reference) return setupError("reference: " + reference.error().message);
    for (int i = 0; i < reference->size(); ++i)
      r.setpoints.push_back({c.reference[static_cast<std::size_t>(i)].time, reference->full(i)});

    // Plant, integrator, loop.
    auto kind = integratorKind(spec.integrator);
    if (!kind) return setupError(kind.error().message);
    const Model plant_model = applyMismatch(model, spec.mismatch);
    sim::PlantOptions plant_options;
    plant_options.speed_limit = spec.control_path == ControlPath::kStack && spec.motor_speed_limit;
    sim::Plant plant(plant_model, plant_options);
    auto integrator = sim::makeIntegrator(*kind, plant.stateSize());
    sim::ZeroOrderHoldLoop loop(plant, *integrator, {spec.duration, 1.0 / spec.control_rate});
    sim::LoopResult result;
    WatchedHandler::Outcome outcome;
    if (spec.control_path == ControlPath::kStack) {
      control::ControlStackOptions stack_options;
      stack_options.period = 1.0 / spec.control_rate;
      auto stack = control::ControlStack::create(model, *params, *reference, stack_options);
      if (!stack) return setupError("control stack: " + stack.error().message);
      const int num_motors = stack->estimator().encoders().numMotors();
      if (auto s = stack->estimator().encoders().calibrate(VectorX::Zero(num_motors)); !s)
        return setupError("encoder calibration: " + s.message());
      StackHandler handler(model, spec, *stack, c.seed);
      result = loop.run(sim::State::Zero(2 * model.nq), handler);
      outcome = handler.outcome();
    } else {
      CaseHandler handler(model, spec, *params, *reference, c.seed);
      result = loop.run(sim::State::Zero(2 * model.nq), handler);
      outcome = handler.outcome();
    }
    r.log = loop.log();
    if (result.status == sim::LoopStatus::kIntegratorFailure) {
      r.status = CaseStatus::kIntegratorFailure;
      r.message = fmt::format("integrator failure ({}) at t = {:.3f} s",
                              advanceName(result.advance_status),
                              result.end_time);
    } else if (outcome.diverged) {
      r.status = CaseStatus::kDiverged;
      r.message = fmt::format("diverged at t = {:.3f} s: {} = {:.4g} out of bounds (unstable)",
                              outcome.diverged_time,
                              model.coordinateName(outcome.diverged_coordinate),
                              outcome.diverged_value);
    } else {
      computeMetrics(model, spec, r);
      if (r.ok() && outcome.unusable_ticks > 0)
        r.message = fmt::format("{} ticks with unusable controller output", outcome.unusable_ticks);
    }
    sampleSnapshots(model, spec, r);
  } catch (const std::exception& e) {
    return setupError(std::string("exception: ") + e.what());
  }
  return finish();
}

std::vector<CaseResult> runCampaign(const Model& model,
                                    const ExperimentSpec& spec,
                                    const CampaignOptions& options) {
  const std::vector<CaseSpec> cases = expandCases(spec);
  std::vector<CaseResult> results(cases.size());
  if (cases.empty()) return results;
  int jobs = options.jobs > 0 ? options.jobs
                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::min(jobs, static_cast<int>(cases.size()));
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  std::size_t finished = 0;
  auto worker = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= cases.size()) return;
      results[i] = runCase(model, spec, cases[i]);
      if (!options.keep_logs) results[i].log = sim::TickLog{};
      const std::lock_guard<std::mutex> lock(progress_mutex);
      ++finished;
      if (options.on_progress) options.on_progress(finished, cases.size());
    }
  };
  if (jobs == 1) {
    worker();
  } else {
    std::vector<std::thread> threads;
    threads.reserve(static_cast<std::size_t>(jobs));
    for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
  }
  return results;
}

}  // namespace softshape::experiment
