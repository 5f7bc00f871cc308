// Campaign runner: cases → closed-loop runs on the simulated robot → metrics.
#include "softshape/experiment/runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unistd.h>

#include "softshape/control/control_stack.hpp"
#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/experiment/campaign.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/data.hpp"
#include "softshape/rig/rig_config.hpp"
#include "softshape/rig/rig_runner.hpp"
#include "softshape/rig/rig_start.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/sensors.hpp"
#include "softshape/twin/emulated_rig.hpp"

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

/// Absolute tolerance per unit of relative tolerance of the error-controlled integrators (q of
/// order 1e-3 rad or m near the straight pose keeps a relative test).
constexpr double kAtolPerRtol = 1e-3;

Expected<sim::IntegratorKind> integratorKind(const std::string& name) {
  if (const auto kind = sim::integratorFromName(name)) return *kind;
  return Error{"integrator '" + name + "': expected " + std::string(sim::integratorNameList())};
}

/// Column of coordinate k's state in a run log (runlog's standard names).
int stateColumn(const Model& model, const runlog::Table& log, int k) {
  return log.column("q_" + runlog::sanitizeName(model.coordinateName(k)));
}

void computeMetrics(const Model& model, const ExperimentSpec& spec, CaseResult& r) {
  const runlog::Table& log = r.log;
  if (log.rows < 2) {
    r.status = CaseStatus::kSetupError;
    r.message = "run too short for metrics";
    return;
  }
  std::vector<double> times(static_cast<std::size_t>(log.rows));
  MatrixX values(log.rows, model.nq);
  for (int i = 0; i < log.rows; ++i) times[static_cast<std::size_t>(i)] = log.at(i, 0);
  for (int k = 0; k < model.nq; ++k) {
    const int col = stateColumn(model, log, k);
    for (int i = 0; i < log.rows; ++i) values(i, k) = log.at(i, col);
  }
  const std::vector<StepResponseOptions> options = defaultStepOptions(model, spec.metrics);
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

/// One case on the emulated rig (real time) or on the rig of spec.rig_file: the rig's backend of
/// the one closed loop (rig::RigRunner), its streamed log read back for the metrics. The rig's
/// first tick is one period after the start; the case log's t counts from the first tick, and
/// ends before the ramp-down that follows the duration.
void runOnRig(const Model& model,
              const Model& plant_base,
              const ExperimentSpec& spec,
              const CaseSpec& c,
              const control::ControllerParams& params,
              const control::SetpointReference& reference,
              CaseResult& r) {
  const auto setupError = [&r](const std::string& message) {
    r.status = CaseStatus::kSetupError;
    r.message = message;
  };
  if (spec.control_path != ControlPath::kStack)
    return setupError(std::string("the ") + toString(spec.backend) +
                      " backend drives motor currents: it runs the stack path only (--path stack)");
  SteadyClock clock;
  const Model plant_model = applyMismatch(plant_base, spec.mismatch);
  // `started` points into one of the two: an emulated rig (which holds its emulators and, after
  // them, the runner on them) or a rig file's devices.
  std::optional<twin::EmulatedRig> emulated;
  rig::StartedRig* started = nullptr;
  std::optional<rig::StartedRig> on_devices;
  if (spec.backend == ExperimentBackend::kVirtual) {
    twin::EmulatedRigOptions o;
    o.rate_hz = spec.control_rate;
    auto e = twin::startEmulatedRig(model, plant_model, params, reference, o, clock);
    if (!e) return setupError(e.error().message);
    emulated = std::move(*e);
    started = &emulated->started;
    emulated->release();
  } else {
    auto file = rig::loadRigFile(spec.rig_file, model);
    if (!file) return setupError(file.error().message);
    rig::RigConfig config = *file;
    config.rate_hz = spec.control_rate;
    auto s = rig::startRig(model, params, reference, config, clock);
    if (!s) return setupError(s.error().message);
    on_devices = std::move(*s);
    started = &*on_devices;
  }
  const std::string log_path =
      (std::filesystem::temp_directory_path() /
       fmt::format("softshape_case_{}_{}_{}.csv", ::getpid(), c.index, c.seed))
          .string();
  rig::RunOptions ro;
  ro.duration_s = spec.duration;
  ro.log_path = log_path;
  ro.metadata = caseMetadata(model, spec, c);
  const rig::RunReport report = started->runner->run(ro);
  auto file = runlog::readLog(log_path);
  std::error_code ec;
  std::filesystem::remove(log_path, ec);
  std::filesystem::remove(runlog::sidecarPath(log_path), ec);
  if (!report.log_complete) {
    r.status = CaseStatus::kDeviceFault;
    r.message = report.log_error;
    return;
  }
  if (!file) return setupError("rig log: " + file.error().message);
  r.log = std::move(file->table);
  const int tc = r.log.column("t");
  if (tc >= 0 && r.log.rows > 0) {
    const double t0 = r.log.at(0, tc);
    for (int row = 0; row < r.log.rows; ++row)
      r.log.values[static_cast<std::size_t>(row) * r.log.columns.size() +
                   static_cast<std::size_t>(tc)] -= t0;
  }
  // The ramp-down after the duration is the rig winding down, not the response: the metrics see
  // the ticks up to the duration only (the rig's own log keeps them all).
  const int stopping = r.log.column("stopping");
  if (stopping >= 0) {
    int keep = r.log.rows;
    for (int row = 0; row < r.log.rows; ++row) {
      if (r.log.at(row, stopping) != 0.0) {
        keep = row;
        break;
      }
    }
    r.log.rows = keep;
  }
  r.loop.ticks = static_cast<std::int64_t>(report.ticks);
  if (report.signal != 0) {
    r.status = CaseStatus::kInterrupted;
    r.message = fmt::format("stopped by signal {} (ramp-down, torque off)", report.signal);
    return;
  }
  if (report.fault != rig::RigFault::kNone || !report.torque_off_confirmed) {
    r.status = CaseStatus::kDeviceFault;
    r.message = report.fault != rig::RigFault::kNone ? report.fault_message
                                                     : std::string("torque off not confirmed");
    return;
  }
  computeMetrics(model, spec, r);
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
      q[k] = r.log.at(best, stateColumn(model, r.log, k));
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
  return (z ^ (z >> 31)) & runlog::kMaxSeed;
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
    case CaseStatus::kDeviceFault:
      return "device fault";
    case CaseStatus::kInterrupted:
      return "interrupted";
    case CaseStatus::kNotRun:
      return "not run";
  }
  return "?";
}

namespace {

/// Puts a controller or reference factor's value into the case; spec and robot factors are applied
/// when the case runs (caseExperimentSpec, caseModels).
void applyCaseFactor(const FactorTarget& t, double v, CaseSpec& c) {
  if (t.kind == FactorTarget::Kind::kReference) {
    c.reference[static_cast<std::size_t>(t.setpoint)].target[t.element] = v;
    return;
  }
  if (t.kind != FactorTarget::Kind::kController) return;
  if (t.controller >= 0 && static_cast<std::size_t>(t.controller) != c.controller_index) return;
  ControllerSpec& k = c.controller;
  if (t.field == "p") {
    k.p = static_cast<int>(std::lround(v));
    return;
  }
  VectorX& g = t.field == "kp"   ? k.kp
               : t.field == "kd" ? k.kd
               : t.field == "ki" ? k.ki
                                 : k.deadband;
  if (t.field == "deadband" && g.size() == 0) g = VectorX::Zero(1);
  if (t.element < 0) {
    g.setConstant(v);
  } else if (t.element < g.size()) {
    g[t.element] = v;
  } else {
    // One value broadcast: expand to the element asked for (the rest keep the value).
    const double base = g.size() > 0 ? g[0] : 0.0;
    const Index old = g.size();
    g.conservativeResize(t.element + 1);
    for (Index i = old; i < g.size(); ++i) g[i] = base;
    g[t.element] = v;
  }
}

/// The campaign's cases: controller × scenario (grid point × draw).
std::vector<CaseSpec> expandCampaign(const ExperimentSpec& spec) {
  const CampaignSpec& cp = spec.campaign;
  const std::size_t scenarios = cp.scenarios();
  const std::size_t draws = std::max<std::size_t>(cp.draws, 1);
  std::vector<std::optional<FactorTarget>> targets;
  for (const auto& f : cp.factors) {
    auto t = resolveFactorPath(f.path, spec);
    targets.push_back(t ? std::optional<FactorTarget>(*t) : std::nullopt);
  }
  // Factor values per scenario (shared by the controllers).
  std::vector<std::vector<double>> values(scenarios, std::vector<double>(cp.factors.size(), 0.0));
  for (std::size_t sc = 0; sc < scenarios; ++sc) {
    std::size_t grid = sc / draws;
    std::vector<std::size_t> level(cp.axis_sizes.size(), 0);
    for (std::size_t a = cp.axis_sizes.size(); a-- > 0;) {
      level[a] = grid % cp.axis_sizes[a];
      grid /= cp.axis_sizes[a];
    }
    const std::uint64_t seed = drawSeed(spec.seed, sc);
    for (std::size_t fi = 0; fi < cp.factors.size(); ++fi) {
      const FactorSpec& f = cp.factors[fi];
      values[sc][fi] = f.axis >= 0 ? f.values[level[static_cast<std::size_t>(f.axis)]]
                                   : drawFactor(f, caseSeed(seed, fi));
    }
  }
  std::vector<CaseSpec> cases;
  for (std::size_t ci = 0; ci < spec.controllers.size(); ++ci) {
    for (std::size_t sc = 0; sc < scenarios; ++sc) {
      CaseSpec c;
      c.index = cases.size();
      c.controller_index = ci;
      c.level_index = sc;
      c.scenario = sc;
      c.controller = spec.controllers[ci];
      c.reference = spec.reference;
      c.factor_values = values[sc];
      for (std::size_t fi = 0; fi < cp.factors.size(); ++fi)
        if (targets[fi]) applyCaseFactor(*targets[fi], values[sc][fi], c);
      c.variation = fmt::format("#{}", sc);
      c.variation_value = static_cast<double>(sc);
      c.seed = caseSeed(spec.seed, c.index);
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

}  // namespace

std::vector<CaseSpec> expandCases(const ExperimentSpec& spec) {
  if (!spec.campaign.factors.empty()) return expandCampaign(spec);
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

loop::SimBackendOptions simBackendOptions(const ExperimentSpec& spec,
                                          sim::IntegratorKind integrator,
                                          std::uint64_t seed) {
  loop::SimBackendOptions o;
  o.integrator = integrator;
  o.integrator_options.rtol = spec.rtol;
  o.integrator_options.atol = kAtolPerRtol * spec.rtol;
  const bool real_motor = spec.control_path == ControlPath::kStack && !spec.ideal_actuator;
  o.plant.torque_limit = real_motor;
  o.plant.speed_limit = real_motor && spec.motor_speed_limit;
  o.state_noise = spec.noise;
  o.imu.noise_std = spec.noise.angle_std;
  o.imu.bias_std = 0.0;
  o.imu.drift_std = 0.0;
  o.imu.rate = spec.control_rate;
  o.seed = seed;
  return o;
}

nlohmann::json caseMetadata(const Model& model,
                            const ExperimentSpec& campaign_spec,
                            const CaseSpec& c) {
  // The case's own values of the campaign's spec-level factors (duration, noise, mismatch, ...).
  auto case_spec = caseExperimentSpec(campaign_spec, c);
  const ExperimentSpec& spec = case_spec ? *case_spec : campaign_spec;
  const auto values = [](const VectorX& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  nlohmann::json j = nlohmann::json::object();
  j["robot"] = model.name;
  j["robot_source"] = model.source;
  j["spec"] = spec.source;
  j["experiment"] = spec.id;
  j["path"] = loop::toString(spec.control_path);
  j["backend"] = toString(spec.backend);
  j["integrator"] = spec.integrator;
  j["rtol"] = spec.rtol;
  j["atol"] = kAtolPerRtol * spec.rtol;
  j["seed"] = c.seed;              // this case's seed (derived)
  j["campaign_seed"] = spec.seed;  // the spec's seed and the case index re-derive it (caseSeed)
  j["case_index"] = c.index;
  j["rate_hz"] = spec.control_rate;
  j["duration_s"] = spec.duration;
  j["controller"] = c.controller.label;
  j["law"] = c.controller.law;
  j["gains"] = {{"kp", values(c.controller.kp)},
                {"kd", values(c.controller.kd)},
                {"ki", values(c.controller.ki)},
                {"p", c.controller.p}};
  j["variation"] = c.variation;
  j["mismatch"] = {{"stiffness_scale", spec.mismatch.stiffness_scale},
                   {"damping_scale", spec.mismatch.damping_scale},
                   {"mass_scale", spec.mismatch.mass_scale}};
  if (spec.mismatch.tendon_offset_scale != 1.0)
    j["mismatch"]["tendon_offset_scale"] = spec.mismatch.tendon_offset_scale;
  if (!spec.campaign.factors.empty()) {
    // The varied fields and their values in this case (docs/experiments.md "Campaigns").
    nlohmann::json factors = nlohmann::json::object();
    for (std::size_t i = 0; i < spec.campaign.factors.size() && i < c.factor_values.size(); ++i)
      factors[spec.campaign.factors[i].path] = c.factor_values[i];
    j["factors"] = factors;
    j["scenario"] = c.scenario;
  }
  j["noise"] = {{"angle_std", spec.noise.angle_std},
                {"length_std", spec.noise.length_std},
                {"angle_rate_std", spec.noise.angle_rate_std},
                {"length_rate_std", spec.noise.length_rate_std}};
  j["motor_speed_limit"] = spec.motor_speed_limit;
  j["ideal_actuator"] = spec.ideal_actuator;
  return j;
}

std::vector<StepResponseOptions> defaultStepOptions(const Model& model, const MetricSpec& metrics) {
  std::vector<StepResponseOptions> options(static_cast<std::size_t>(model.nq));
  for (int k = 0; k < model.nq; ++k) {
    auto& o = options[static_cast<std::size_t>(k)];
    o.band_fraction = metrics.band_fraction;
    o.band_floor = model.isAngle(k) ? metrics.angle_floor : metrics.length_floor;
    o.zero_step_threshold = std::max(o.band_floor, 1e-12);
    o.overshoot_floor = o.band_floor;
    o.steady_state_fraction = metrics.steady_state_fraction;
    o.settling_reference =
        metrics.settle_at_target ? SettlingReference::kTarget : SettlingReference::kSteadyState;
    o.no_overshoot_peak = metrics.peak_is_settling ? NoOvershootPeak::kSettlingTime
                                                   : NoOvershootPeak::kMaximumApproach;
  }
  return options;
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
  if (m.tendon_offset_scale != 1.0) {
    // τ = J_T F with column j = (d_x, d_y, −1) on tendon j's segment: the bending rows scale.
    for (auto& t : plant.tendons) t.offset *= m.tendon_offset_scale;
    for (int k = 0; k < plant.nq && k < plant.tendon_jacobian.rows(); ++k)
      if (plant.isAngle(k)) plant.tendon_jacobian.row(k) *= m.tendon_offset_scale;
  }
  return plant;
}

CaseResult runCase(const Model& campaign_model,
                   const ExperimentSpec& campaign_spec,
                   const CaseSpec& c) {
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
    // The case's spec and models: the campaign's spec-level and robot-file factors applied.
    auto case_spec = caseExperimentSpec(campaign_spec, c);
    if (!case_spec) return setupError(case_spec.error().message);
    auto models = caseModels(campaign_model, campaign_spec, c);
    if (!models) return setupError(models.error().message);
    const ExperimentSpec& spec = *case_spec;
    const Model& model = models->nominal;
    // Controller.
    auto law = control::parseControlLaw(c.controller.law);
    if (!law) return setupError(law.error().message);
    control::ControllerConfig config;
    config.law = *law;
    config.kp = c.controller.kp;
    config.kd = c.controller.kd;
    config.ki = control::hasIntegral(*law) ? c.controller.ki : VectorX();
    config.p = c.controller.p;
    config.deadband = c.controller.deadband;  // empty = none; one value or one per coordinate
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

    if (spec.backend != ExperimentBackend::kSim) {
      runOnRig(model, models->plant, spec, c, *params, *reference, r);
      return finish();
    }
    // Loop and simulated robot (the plant gets the spec's mismatch).
    auto kind = integratorKind(spec.integrator);
    if (!kind) return setupError(kind.error().message);
    loop::LoopOptions loop_options;
    loop_options.path = spec.control_path;
    loop_options.period = 1.0 / spec.control_rate;
    loop_options.duration = spec.duration;
    loop_options.divergence_angle = spec.divergence_angle;
    auto closed_loop = loop::ClosedLoop::create(model, *params, *reference, loop_options);
    if (!closed_loop) return setupError(closed_loop.error().message);
    const Model plant_model = applyMismatch(models->plant, spec.mismatch);
    auto backend = loop::SimBackend::create(plant_model, simBackendOptions(spec, *kind, c.seed));
    if (!backend) return setupError("simulated robot: " + backend.error().message);
    const loop::LoopResult result = closed_loop->run(**backend);
    r.log = closed_loop->log();
    r.loop = result;
    if (spec.control_path == ControlPath::kStack) r.saturation = (*backend)->saturation();
    if (result.status == loop::LoopStatus::kBackendFailure) {
      r.status = result.ticks == 0 ? CaseStatus::kSetupError : CaseStatus::kIntegratorFailure;
      r.message = result.message;
    } else if (result.status == loop::LoopStatus::kDiverged) {
      r.status = CaseStatus::kDiverged;
      r.message = result.message;
    } else {
      computeMetrics(model, spec, r);
      if (r.ok() && result.unusable_ticks > 0)
        r.message = fmt::format("{} ticks with unusable controller output", result.unusable_ticks);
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
  const std::vector<CaseSpec> all = expandCases(spec);
  std::vector<CaseSpec> subset;
  for (const std::size_t i : options.indices)
    if (i < all.size()) subset.push_back(all[i]);
  const std::vector<CaseSpec>& cases = options.indices.empty() ? all : subset;
  std::vector<CaseResult> results(cases.size());
  if (cases.empty()) return results;
  int jobs = options.jobs > 0 ? options.jobs
                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::min(jobs, static_cast<int>(cases.size()));
  if (spec.backend != ExperimentBackend::kSim) jobs = 1;  // one rig, in real time: case by case
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  std::size_t finished = 0;
  auto worker = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= cases.size()) return;
      if (options.stop_requested && options.stop_requested()) {
        results[i].spec = cases[i];
        results[i].status = CaseStatus::kNotRun;
        results[i].message = "the campaign was stopped before this case";
        continue;
      }
      results[i] = runCase(model, spec, cases[i]);
      if (!options.keep_logs) results[i].log = runlog::Table{};
      const std::lock_guard<std::mutex> lock(progress_mutex);
      if (options.on_result) options.on_result(results[i]);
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
