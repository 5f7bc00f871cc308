#include "softshape/rig/rig_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <limits>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/hw/xh430.hpp"
#include "softshape/rt/log_writer.hpp"
#include "softshape/rt/realtime_setup.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::rig {

const char* toString(RigFault fault) noexcept {
  switch (fault) {
    case RigFault::kNone:
      return "none";
    case RigFault::kSafety:
      return "safety supervisor";
    case RigFault::kMotorHardwareError:
      return "motor hardware error";
    case RigFault::kImuReset:
      return "IMU reset";
    case RigFault::kControllerUnusable:
      return "controller output unusable";
  }
  return "?";
}

rt::SafetyConfig makeSafetyConfig(const Model& model, const RigConfig& config) {
  rt::SafetyConfig s;
  const auto& motors = model.motors;
  for (const auto& m : motors) {
    const double lim = m.current_unit * static_cast<double>(std::min<int>(
                                            m.current_limit, config.current_limit_lsb));
    s.max_abs_current.push_back(
        config.safety.max_current_a > 0.0 ? std::min(config.safety.max_current_a, lim) : lim);
  }
  for (const auto& t : model.tendons) {
    double max_tension = 1e3;
    if (t.motor >= 0 && t.motor < static_cast<int>(motors.size())) {
      const auto& m = motors[static_cast<std::size_t>(t.motor)];
      max_tension = 1.01 * m.torque_constant * m.current_unit *
                    static_cast<double>(m.current_limit) / m.spool_radius;
    }
    s.min_tension.push_back(0.0);
    s.max_tension.push_back(max_tension);
  }
  rt::BoundBox box;
  const auto& lim = model.limits;
  for (int k = 0; k < model.nq; ++k) {
    if (!model.isAngle(k)) {
      box.lower.push_back(lim.min_elongation - config.safety.workspace_margin_m);
      box.upper.push_back(lim.max_elongation + config.safety.workspace_margin_m);
    } else {
      box.lower.push_back(-lim.max_bending - config.safety.workspace_margin_rad);
      box.upper.push_back(lim.max_bending + config.safety.workspace_margin_rad);
    }
  }
  s.workspace.push_back(box);
  // Sensors: the IMUs first, then the motors.
  s.max_sensor_age.assign(model.imus.size() + motors.size(), config.safety.max_sensor_age_s);
  s.max_consecutive_bus_errors = config.safety.max_consecutive_bus_errors;
  s.ramp_down_ticks = config.safety.ramp_down_ticks;
  return s;
}

RigRunner::RigRunner(const Model& model,
                     control::ControlStack stack,
                     RigConfig config,
                     Clock& clock)
    : model_(&model), stack_(std::move(stack)), config_(std::move(config)), clock_(clock) {}

RigRunner::~RigRunner() = default;

Expected<std::unique_ptr<RigRunner>> RigRunner::create(
    const Model& model,
    control::ControlStack stack,
    RigConfig config,
    hw::SerialPort& bus_port,
    const std::vector<hw::SerialPort*>& imu_ports,
    Clock& clock) {
  if (config.motors.size() != model.motors.size())
    return Error{config.source + ": " + std::to_string(config.motors.size()) +
                 " motors: expected " + std::to_string(model.motors.size()) + " (robot '" +
                 model.name + "')"};
  if (config.imus.size() != model.imus.size() || imu_ports.size() != model.imus.size())
    return Error{config.source + ": " + std::to_string(imu_ports.size()) + " IMU ports: expected " +
                 std::to_string(model.imus.size())};
  if (model.motors.size() > kMaxLogMotors || model.tendons.size() > kMaxLogMotors ||
      model.imus.size() > kMaxLogImus || static_cast<std::size_t>(model.nq) > kMaxLogCoordinates)
    return Error{"robot '" + model.name +
                 "' is larger than the rig log record (motors and tendons <= 8, IMUs <= 4, nq <= "
                 "12)"};
  if (!(config.rate_hz >= 1.0 && config.rate_hz <= 1000.0))
    return Error{config.source + ": loop.rate: value " + std::to_string(config.rate_hz) +
                 ": expected 1 .. 1000 Hz"};
  for (auto* p : imu_ports)
    if (p == nullptr) return Error{"RigRunner: null IMU port"};

  std::unique_ptr<RigRunner> r(new RigRunner(model, std::move(stack), std::move(config), clock));
  r->safety_config_ = makeSafetyConfig(model, r->config_);
  if (Status s = rt::validateSafetyConfig(r->safety_config_); !s)
    return Error{"rig safety config: " + s.message()};
  hw::DynamixelBusOptions bo;
  for (const auto& m : r->config_.motors) bo.ids.push_back(m.id);
  bo.reply_timeout =
      std::chrono::nanoseconds(static_cast<std::int64_t>(r->config_.reply_timeout_ms * 1e6));
  bo.use_fast_sync_read = r->config_.fast_sync_read;
  bo.retries = 3;  // setup transactions only (per-tick calls never retry)
  try {
    r->bus_ = std::make_unique<hw::DynamixelBus>(bus_port, bo);
  } catch (const SetupError& e) {
    return Error{r->config_.source + ": " + e.what()};
  }
  for (std::size_t k = 0; k < imu_ports.size(); ++k) {
    hw::Bno055Config bc;
    bc.port_name = r->config_.imus[k].name + " on " + r->config_.imus[k].port;
    bc.reply_timeout =
        std::chrono::milliseconds(std::max<long>(1, std::lround(r->config_.imu_reply_timeout_ms)));
    r->imus_.push_back(std::make_unique<hw::Bno055>(*imu_ports[k], clock, bc));
  }
  return r;
}

Status RigRunner::setup() {
  hw::DynamixelMotorConfig mc;
  mc.return_delay_time = config_.return_delay_time;
  mc.current_limit_lsb = config_.current_limit_lsb;
  mc.enable_torque = true;
  if (Status s = bus_->checkAndConfigure(mc); !s)
    return Error{"bus " + config_.bus_port + ": " + s.message()};
  auto fail = [&](const std::string& message) -> Status {
    (void)bus_->torqueOff();
    return Error{message};
  };
  // A BNO055 setup is retried (up to 3 attempts): a lost or garbled UART reply during the mode
  // switch is not worth refusing the run for, a dead chip fails all three.
  for (auto& imu : imus_) {
    Status s = imu->setup();
    for (int attempt = 1; attempt < 3 && !s; ++attempt) s = imu->setup();
    if (!s) return fail(s.message());
  }

  // Encoder zero offsets at the straight start pose: mean of a few complete sync reads.
  const std::size_t nm = bus_->motorCount();
  VectorX angles = VectorX::Zero(static_cast<Index>(nm));
  int good = 0;
  for (int attempt = 0; attempt < 50 && good < 5; ++attempt) {
    if (bus_->syncReadState() != hw::IoStatus::kOk) continue;
    for (std::size_t k = 0; k < nm; ++k)
      angles[static_cast<Index>(k)] += bus_->states()[k].position_rad;
    ++good;
  }
  if (good < 5)
    return fail("bus " + config_.bus_port +
                ": no 5 complete sync reads for the encoder calibration");
  angles /= static_cast<double>(good);
  if (Status s = stack_.estimator().encoders().calibrate(angles); !s)
    return fail("encoder calibration: " + s.message());

  // IMU mounts (robot file or rig.yaml) and each IMU's world alignment at the straight pose:
  // P = Wᵀ Q M = C (product of the segment mounts), so W = Q⁰ M Cᵀ.
  ImuMap& map = stack_.estimator().imuMap();
  ImuCalibration cal = ImuMap::nominalCalibration(*model_);
  for (std::size_t k = 0; k < imus_.size(); ++k) {
    if (config_.imus[k].mount)
      cal.imu_tip[k] = config_.imus[k].mount->toRotationMatrix().transpose();
    hw::QuaternionReading reading;
    bool ok = false;
    for (int attempt = 0; attempt < 20 && !ok; ++attempt) {
      reading = imus_[k]->readQuaternion();
      ok = reading.status == hw::IoStatus::kOk || reading.status == hw::IoStatus::kStale;
    }
    if (!ok)
      return fail("IMU " + config_.imus[k].name + " on " + config_.imus[k].port +
                  ": no quaternion for the calibration (" + hw::toString(reading.status) + ")");
    Matrix3 c = Matrix3::Identity();
    const int seg = map.segmentOfImu(static_cast<int>(k));
    for (int i = 0; i <= seg; ++i) c = c * map.mountRotation(i);
    cal.world_base[k] =
        reading.orientation.normalized().toRotationMatrix() * cal.imu_tip[k] * c.transpose();
  }
  if (Status s = map.setCalibration(cal); !s) return fail("IMU calibration: " + s.message());
  stack_.reset();
  return Status::ok();
}

namespace {

/// One log row: runlog's standard columns (runlog::columnNames), then the rig's own.
bool writeCsvRecord(std::FILE* f, const Model& model, const RigLogRecord& r) {
  const auto nq = static_cast<std::size_t>(model.nq);
  const auto nt = static_cast<std::size_t>(model.numTendons());
  const std::size_t nm = model.motors.size();
  const std::size_t ni = model.imus.size();
  int rc = std::fprintf(f, "%.17g", r.t);
  const auto num = [&rc, f](double v) { rc |= std::fprintf(f, ",%.17g", v); };
  for (std::size_t k = 0; k < nq; ++k) num(r.q[k]);  // q_: the estimate is all a rig knows
  for (std::size_t k = 0; k < nq; ++k) num(r.qdot[k]);
  for (std::size_t k = 0; k < nq; ++k) num(r.q[k]);  // q_est_
  for (std::size_t k = 0; k < nq; ++k) num(r.qdot[k]);
  for (std::size_t k = 0; k < nq; ++k) num(r.q_bar[k]);
  for (std::size_t k = 0; k < nq; ++k) num(r.tau[k]);
  for (std::size_t j = 0; j < nt; ++j) num(r.tension_cmd[j]);
  for (std::size_t j = 0; j < nt; ++j) {
    // Applied tension: the present current through the motor model (NaN without a motor).
    const int m = model.tendons[j].motor;
    num(m < 0 ? std::numeric_limits<double>::quiet_NaN()
              : std::max(0.0,
                         currentLsbToTension(model.motors[static_cast<std::size_t>(m)],
                                             r.present_current_lsb[m])));
  }
  for (std::size_t k = 0; k < nm; ++k)
    num(currentLsbToDeviceCurrent(model.motors[k], r.goal_current_lsb[k]));
  for (std::size_t k = 0; k < nm; ++k)
    num(currentLsbToDeviceCurrent(model.motors[k], r.present_current_lsb[k]));
  rc |= std::fprintf(f,
                     ",%u,%u,%.9g,%.9g,%llu",
                     r.stack_status,
                     r.bus_status,
                     r.io_s,
                     r.compute_s,
                     static_cast<unsigned long long>(r.tick));
  for (std::size_t k = 0; k < ni; ++k) rc |= std::fprintf(f, ",%u", r.imu_status[k]);
  rc |= std::fprintf(f, ",%u,%u,%u,%u", r.safety_action, r.safety_reason, r.fault, r.stopping);
  for (std::size_t k = 0; k < nm; ++k) num(r.motor_angle[k]);
  for (std::size_t k = 0; k < nm; ++k) rc |= std::fprintf(f, ",%d", r.goal_current_lsb[k]);
  for (std::size_t k = 0; k < nm; ++k) rc |= std::fprintf(f, ",%d", r.present_current_lsb[k]);
  for (std::size_t k = 0; k < ni; ++k)
    rc |= std::fprintf(f,
                       ",%.9g,%.9g,%.9g,%.9g",
                       r.imu_quat[k][0],
                       r.imu_quat[k][1],
                       r.imu_quat[k][2],
                       r.imu_quat[k][3]);
  rc |= std::fprintf(f, "\n");
  return rc >= 0;
}

std::string csvHeader(const Model& model) {
  std::string h;
  for (const std::string& c : runlog::columnNames(model)) h += (h.empty() ? "" : ",") + c;
  h += ",tick";
  const auto imus = runlog::sanitizeName;
  for (const auto& imu : model.imus) h += ",status_" + imus(imu.name);
  h += ",safety_action,safety_reason,fault,stopping";
  const auto motors = runlog::motorIds(model);
  for (const auto& m : motors) h += ",angle_" + m;
  for (const auto& m : motors) h += ",goal_lsb_" + m;
  for (const auto& m : motors) h += ",present_lsb_" + m;
  for (const auto& imu : model.imus) {
    const std::string n = runlog::sanitizeName(imu.name);
    h += "," + n + "_w," + n + "_x," + n + "_y," + n + "_z";
  }
  return h + "\n";
}

double seconds(Clock::Duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

RunReport RigRunner::run(const RunOptions& options) {
  RunReport report;
  const Model& model = *model_;
  const std::size_t nm = bus_->motorCount();
  const std::size_t ni = imus_.size();
  const auto nq = static_cast<std::size_t>(model.nq);
  const auto na = static_cast<std::size_t>(model.numActuated());

  if (config_.lock_memory) report.notes.push_back(rt::lockMemory().message);
  if (config_.sched_fifo_priority > 0)
    report.notes.push_back(rt::configureSchedFifo(config_.sched_fifo_priority).message);

  // Log: CSV through the LogWriter thread (the loop only pushes).
  std::FILE* file = nullptr;
  if (!options.log_path.empty()) {
    file = std::fopen(options.log_path.c_str(), "w");
    if (file == nullptr) {
      report.notes.push_back("cannot write the log '" + options.log_path + "': running without it");
    } else {
      std::fputs(csvHeader(model).c_str(), file);
      nlohmann::json meta = runlog::baseMetadata();
      meta["robot"] = model.name;
      meta["robot_source"] = model.source;
      meta["path"] = "stack";
      meta["backend"] = "devices";
      meta["rate_hz"] = config_.rate_hz;
      meta["duration_s"] = options.duration_s;
      meta["rig"] = config_.source;
      for (const auto& [key, value] : options.metadata.items()) meta[key] = value;
      std::ofstream side(runlog::sidecarPath(options.log_path));
      side << meta.dump(2) << '\n';
      if (!side)
        report.notes.push_back("cannot write the log metadata '" +
                               runlog::sidecarPath(options.log_path) + "'");
    }
  }
  using Writer = rt::LogWriter<RigLogRecord, kLogQueueCapacity>;
  auto writer = std::make_unique<Writer>(
      [file, &model](const RigLogRecord& r) {
        return file == nullptr || writeCsvRecord(file, model, r);
      },
      [file] {
        if (file != nullptr) std::fflush(file);
      });
  writer->start();

  rt::SafetySupervisor supervisor(safety_config_);
  rt::LoopConfig lc;
  lc.period =
      std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(1e9 / config_.rate_hz)));
  lc.handle_signals = false;  // signals start the ramp-down instead of ending the loop at once
  rt::PeriodicLoop loop(clock_, lc);
  std::optional<rt::ScopedStopSignals> signals;
  if (options.handle_signals) signals.emplace();
  // Only this run's own guard counts (a stale flag from an earlier guard must not stop it).
  const auto pending_signal = [&signals]() noexcept {
    return signals ? rt::ScopedStopSignals::pendingSignal() : 0;
  };

  SensorMeasurement meas = stack_.makeMeasurement();
  control::ControlOutput out = stack_.makeOutput();
  std::vector<double> currents(nm, 0.0);
  std::vector<double> units(nm);
  std::vector<int> limits(nm);
  for (std::size_t k = 0; k < nm; ++k) {
    units[k] = model.motors[k].current_unit;
    limits[k] = std::min<int>(model.motors[k].current_limit, config_.current_limit_lsb);
  }
  std::vector<std::int16_t> goal(nm, 0);
  std::vector<double> ages(ni + nm, 0.0);
  std::vector<double> last_fresh(ni + nm, 0.0);
  std::vector<double> ramp_start(nm, 0.0);
  std::uint32_t ramp_k = 0;
  bool stopping = false;
  RigFault fault = RigFault::kNone;
  rt::SafetyVerdict last_verdict{};
  std::uint64_t fault_tick = 0;
  hw::IoStatus torque_status = hw::IoStatus::kTimeout;
  bool torque_sent = false;
  const std::uint32_t ramp_ticks = std::max<std::uint32_t>(1, config_.safety.ramp_down_ticks);
  const Clock::TimePoint origin = clock_.now();
  stop_requested_.store(false, std::memory_order_release);

  auto tick = [&](const rt::TickInfo& info) noexcept -> bool {
    const double t = seconds(info.deadline - origin);
    if (options.pre_tick) {
      try {
        options.pre_tick(info.index, t, bus_->counters().transactions);
      } catch (...) {
      }
    }
    RigLogRecord rec;
    rec.tick = info.index;
    rec.t = t;
    const Clock::TimePoint io0 = clock_.now();
    bool imu_reset = false;
    for (std::size_t k = 0; k < ni; ++k) {
      const hw::QuaternionReading r = imus_[k]->readQuaternion();
      rec.imu_status[k] = static_cast<std::uint8_t>(r.status);
      // A repeated sample (kStale) still shows a live device: the fusion runs at 100 Hz and a
      // still robot gives identical bytes. The watchdog measures the time since it last answered.
      if (r.status == hw::IoStatus::kOk || r.status == hw::IoStatus::kStale) last_fresh[k] = t;
      if (r.device_reset) imu_reset = true;
      const auto& o = r.orientation;
      meas.imu_quaternions.col(static_cast<Index>(k)) << o.w(), o.x(), o.y(), o.z();
      meas.imu_time[static_cast<Index>(k)] = last_fresh[k];
      rec.imu_quat[k][0] = o.w();
      rec.imu_quat[k][1] = o.x();
      rec.imu_quat[k][2] = o.y();
      rec.imu_quat[k][3] = o.z();
    }
    const hw::IoStatus bus_status = bus_->syncReadState();
    Clock::Duration io = clock_.now() - io0;
    rec.bus_status = static_cast<std::uint8_t>(bus_status);
    bool hardware_error = false;
    const auto states = bus_->states();
    for (std::size_t k = 0; k < nm; ++k) {
      const auto& s = states[k];
      if (s.status == hw::IoStatus::kOk) last_fresh[ni + k] = t;
      if (s.hardware_error != 0 || (s.error_byte & 0x80u) != 0) hardware_error = true;
      meas.motor_angles[static_cast<Index>(k)] = s.position_rad;
      rec.motor_angle[k] = meas.motor_angles[static_cast<Index>(k)];
      rec.present_current_lsb[k] = s.current_lsb;
    }
    meas.time = t;
    const Clock::TimePoint c0 = clock_.now();
    const control::TickStatus ts = stack_.tick(meas, out);
    rec.compute_s = seconds(clock_.now() - c0);
    rec.stack_status = static_cast<std::uint8_t>(ts);
    for (std::size_t k = 0; k < nm; ++k)
      currents[k] = static_cast<double>(out.current_lsb[static_cast<Index>(k)]) * units[k];
    for (std::size_t k = 0; k < ages.size(); ++k) ages[k] = t - last_fresh[k];

    rt::SafetyInputs in;
    in.motor_current = currents;
    in.tendon_tension =
        std::span<const double>(out.tensions.data(), static_cast<std::size_t>(out.tensions.size()));
    in.q = std::span<const double>(out.q.data(), nq);
    in.sensor_age = ages;
    in.bus_error = bus_status != hw::IoStatus::kOk && !hardware_error;
    const rt::SafetyVerdict verdict = supervisor.check(in);
    supervisor.apply(verdict, currents);

    bool torque_off_now = false;
    if (fault == RigFault::kNone) {
      if (hardware_error)
        fault = RigFault::kMotorHardwareError;
      else if (imu_reset)
        fault = RigFault::kImuReset;
      else if (ts == control::TickStatus::kUnusable)
        fault = RigFault::kControllerUnusable;
      else if (verdict.action >= rt::SafetyAction::kRampDown)
        fault = RigFault::kSafety;
      if (fault != RigFault::kNone) fault_tick = info.index;
    }
    if (fault == RigFault::kSafety) {
      last_verdict = supervisor.latchedFault();
      torque_off_now = verdict.action == rt::SafetyAction::kTorqueOff;
    } else if (fault != RigFault::kNone) {
      torque_off_now = true;
    } else {
      if (!stopping && (stop_requested_.load(std::memory_order_acquire) || pending_signal() != 0 ||
                        t >= options.duration_s)) {
        stopping = true;
        ramp_start = currents;
      }
      if (stopping) {
        ++ramp_k;
        const double f = std::max(0.0, 1.0 - static_cast<double>(ramp_k) / ramp_ticks);
        for (std::size_t k = 0; k < nm; ++k) currents[k] = ramp_start[k] * f;
        torque_off_now = ramp_k >= ramp_ticks;
      }
    }
    if (torque_off_now) std::fill(currents.begin(), currents.end(), 0.0);
    for (std::size_t k = 0; k < nm; ++k) {
      const std::int32_t lsb = deviceCurrentToLsb(model.motors[k], currents[k]);
      goal[k] = static_cast<std::int16_t>(std::clamp<std::int32_t>(lsb, -limits[k], limits[k]));
      rec.goal_current_lsb[k] = goal[k];
    }
    const Clock::TimePoint io1 = clock_.now();
    (void)bus_->syncWriteGoalCurrents(goal);
    if (torque_off_now) {
      torque_status = bus_->torqueOff();
      torque_sent = true;
    }
    io += clock_.now() - io1;
    loop.reportIoTime(io);
    rec.io_s = seconds(io);
    rec.safety_action =
        static_cast<std::uint8_t>(torque_off_now ? rt::SafetyAction::kTorqueOff : verdict.action);
    rec.safety_reason = static_cast<std::uint8_t>(
        supervisor.faulted() ? supervisor.latchedFault().reason : verdict.reason);
    rec.fault = static_cast<std::uint8_t>(fault);
    rec.stopping = stopping ? 1 : 0;
    const VectorX& q_bar = stack_.reference().full(stack_.reference().indexAt(t));
    for (std::size_t k = 0; k < nq; ++k) {
      const auto i = static_cast<Index>(k);
      rec.q[k] = out.q[i];
      rec.qdot[k] = out.qdot[i];
      rec.q_bar[k] = q_bar[i];
    }
    for (std::size_t k = 0; k < na; ++k)
      rec.tau[static_cast<std::size_t>(model.actuated_indices[k])] =
          out.tau_a[static_cast<Index>(k)];
    for (Index j = 0; j < out.tensions.size() && j < static_cast<Index>(kMaxLogMotors); ++j)
      rec.tension_cmd[static_cast<std::size_t>(j)] = out.tensions[j];
    (void)writer->push(rec);
    return !torque_off_now;
  };
  const rt::LoopResult lr = loop.run(tick);
  (void)lr;

  // Whatever ended the loop: zero current, torque off (retried), log flushed.
  if (!torque_sent || torque_status != hw::IoStatus::kOk) {
    std::fill(goal.begin(), goal.end(), std::int16_t{0});
    for (int attempt = 0; attempt < 3; ++attempt) {
      (void)bus_->syncWriteGoalCurrents(goal);
      torque_status = bus_->torqueOff();
      if (torque_status == hw::IoStatus::kOk) break;
    }
  }
  writer->stop();
  if (file != nullptr) std::fclose(file);

  report.ticks = lr.ticks;
  const auto counts = writer->counts();
  report.log_written = counts.written;
  report.log_dropped = counts.dropped;
  report.fault = fault;
  report.fault_tick = fault_tick;
  report.verdict = last_verdict;
  if (fault == RigFault::kSafety)
    report.fault_message = rt::describe(last_verdict);
  else if (fault != RigFault::kNone)
    report.fault_message = toString(fault);
  if (fault == RigFault::kMotorHardwareError) {
    for (std::size_t k = 0; k < nm; ++k)
      if (bus_->states()[k].hardware_error != 0)
        report.fault_message +=
            fmt::format("; ID {}: {}",
                        config_.motors[k].id,
                        hw::xh430::describeHardwareError(bus_->states()[k].hardware_error));
  }
  report.signal = pending_signal();
  report.stopped_by_request =
      fault == RigFault::kNone && stopping && (stop_requested_.load() || report.signal != 0);
  report.torque_off_confirmed = torque_status == hw::IoStatus::kOk;
  report.final_q = out.q;
  report.final_q_bar =
      stack_.reference().full(stack_.reference().size() > 0 ? stack_.reference().size() - 1 : 0);
  report.timing_summary = loop.stats().summary();
  report.bus_counters = bus_->counters();
  for (const auto& imu : imus_) report.imu_counters.push_back(imu->counters());
  return report;
}

std::string formatReport(const Model& model, const RunReport& r) {
  std::string s = fmt::format(
      "  ticks {}  log records {} (dropped {})\n", r.ticks, r.log_written, r.log_dropped);
  if (r.fault != RigFault::kNone)
    s += fmt::format("  FAULT at tick {}: {}\n", r.fault_tick, r.fault_message);
  else if (r.stopped_by_request)
    s += r.signal != 0 ? fmt::format("  stopped by signal {}\n", r.signal)
                       : "  stopped by request\n";
  s += fmt::format("  torque off confirmed: {}\n", r.torque_off_confirmed ? "yes" : "NO");
  s += fmt::format("  {:<8} {:>12} {:>12} {:>12}\n", "coord", "target", "final", "error");
  for (int k = 0; k < model.nq && k < r.final_q.size(); ++k) {
    const double target = k < r.final_q_bar.size() ? r.final_q_bar[k] : 0.0;
    const bool passive =
        std::find(model.unactuated_indices.begin(), model.unactuated_indices.end(), k) !=
        model.unactuated_indices.end();
    s += fmt::format("  {:<8} {:>12.6g} {:>12.6g} {:>12.3g}{}\n",
                     model.coordinateName(k),
                     target,
                     r.final_q[k],
                     r.final_q[k] - target,
                     passive ? "  (passive)" : "");
  }
  s += "  timing: " + r.timing_summary + "\n";
  const auto& b = r.bus_counters;
  s +=
      fmt::format("  bus: {} packets, {} timeouts, {} CRC errors, {} malformed, {} device errors\n",
                  b.transactions,
                  b.timeouts,
                  b.crc_errors,
                  b.malformed,
                  b.device_errors);
  for (std::size_t k = 0; k < r.imu_counters.size(); ++k) {
    const auto& c = r.imu_counters[k];
    s += fmt::format("  imu {}: {} reads, {} repeated samples, {} retries, {} timeouts\n",
                     k,
                     c.quaternion_reads,
                     c.stale_reads,
                     c.retries,
                     c.timeouts);
  }
  for (const auto& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

}  // namespace softshape::rig
