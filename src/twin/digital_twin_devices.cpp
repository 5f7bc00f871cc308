#include "softshape/twin/digital_twin_devices.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "softshape/hw/dynamixel/xh430.hpp"
#include "softshape/rt/realtime_setup.hpp"

namespace softshape::twin {

Expected<std::unique_ptr<DigitalTwinDevices>> DigitalTwinDevices::create(
    const Model& model, Clock& clock, DigitalTwinOptions options) {
  std::unique_ptr<DigitalTwinDevices> d(new DigitalTwinDevices());
  try {
    d->robot_ = std::make_unique<SimulatedRobot>(model, options.robot);
  } catch (const SetupError& e) {
    return Error{e.what()};
  }
  if (options.start_frozen) d->robot_->setFrozen(true);

  d->rt_notes_ = std::make_shared<std::vector<std::string>>();
  d->rt_notes_mutex_ = std::make_shared<std::mutex>();
  // Real-time set-up of each emulator thread, run on that thread: the bus emulator at the given
  // priority (the loop waits for it every tick), the BNO055 emulators one step below (their
  // readers wait for them; the loop does not when it reads the IMUs on reader threads). The hook
  // owns shared copies of the note list, so it never refers to a DigitalTwinDevices that is gone.
  const auto realtime_hook = [notes = d->rt_notes_, mutex = d->rt_notes_mutex_](std::string who,
                                                                                int priority) {
    return [priority, notes, mutex, who = std::move(who)] {
      if (priority <= 0) return;
      const rt::RtSetupResult r = rt::configureSchedFifo(priority);
      const std::lock_guard lock(*mutex);
      notes->push_back(who + ": " + r.message);
    };
  };
  // The robot integrates on a thread of its own unless the owner steps it (lockstep): the
  // emulators' replies then only read its last published state. One step below the bus, like the
  // BNO055 emulators: it must keep up with the clock, but a reply never waits for it.
  const int below_bus =
      options.sched_fifo_priority > 0 ? std::max(1, options.sched_fifo_priority - 1) : 0;
  if (!options.robot.lockstep) {
    d->robot_->startRealTime(clock, realtime_hook("robot integrator", below_bus));
  }
  hw::VirtualDynamixelBusOptions bus = options.bus;
  bus.on_thread_start = realtime_hook("bus emulator", options.sched_fifo_priority);
  if (bus.motors.empty()) {
    const auto& motors = model.motors;
    for (std::size_t k = 0; k < motors.size(); ++k) {
      hw::VirtualMotorSpec spec;
      spec.id = static_cast<std::uint8_t>(motors[k].id);
      spec.plant_motor = k;
      spec.direction = +1;
      bus.motors.push_back(spec);
    }
  }
  for (const auto& spec : bus.motors) {
    if (spec.plant_motor >= d->robot_->motorCount())
      return Error{"digital twin: bus motor ID " + std::to_string(spec.id) +
                   " drives plant motor " + std::to_string(spec.plant_motor) + ": expected < " +
                   std::to_string(d->robot_->motorCount())};
    d->ids_.push_back(spec.id);
  }
  d->bus_baud_ = bus.wire_baud;
  auto vbus = hw::VirtualDynamixelBus::create(*d->robot_, bus);
  if (!vbus) return Error{"digital twin: " + vbus.error().message};
  d->bus_ = std::move(*vbus);

  const Clock::TimePoint start = clock.now();
  for (std::size_t k = 0; k < d->robot_->imuCount(); ++k) {
    hw::VirtualBno055Config cfg = options.imu;
    cfg.faults.seed += k;
    cfg.on_thread_start = realtime_hook("IMU " + std::to_string(k) + " emulator", below_bus);
    auto imu =
        hw::VirtualBno055::create(clock, hw::plantOrientationSource(*d->robot_, k, start), cfg);
    if (!imu) return Error{"digital twin: IMU " + std::to_string(k) + ": " + imu.error().message};
    d->imus_.push_back(std::move(*imu));
  }
  return d;
}

DigitalTwinDevices::~DigitalTwinDevices() {
  stopFaults();
  // Emulator threads use the robot: stop them first.
  imus_.clear();
  bus_.reset();
}

void DigitalTwinDevices::stopFaults() noexcept {
  {
    const std::lock_guard lock(faults_mutex_);
    faults_stop_ = true;
  }
  faults_cv_.notify_all();
  if (faults_thread_.joinable()) faults_thread_.join();
  const std::lock_guard lock(faults_mutex_);
  faults_stop_ = false;
}

void DigitalTwinDevices::fire(const DeviceFaultEvent& event) noexcept {
  using Kind = DeviceFaultEvent::Kind;
  const auto id = static_cast<std::uint8_t>(event.target);
  switch (event.kind) {
    case Kind::kMotorSilent:
      bus_->setSilent(id, true);
      break;
    case Kind::kMotorOverload:
      bus_->injectHardwareError(id, hw::xh430::HardwareErrorBit::kOverload);
      break;
    case Kind::kImuReset:
      imus_[static_cast<std::size_t>(event.target)]->reset();
      break;
    case Kind::kImuSilent:
      imus_[static_cast<std::size_t>(event.target)]->setResponding(false);
      break;
  }
}

Status DigitalTwinDevices::checkFaults(const DeviceFaults& faults) const {
  using Kind = DeviceFaultEvent::Kind;
  for (const DeviceFaultEvent& e : faults.events) {
    const bool motor = e.kind == Kind::kMotorSilent || e.kind == Kind::kMotorOverload;
    if (motor && std::find(ids_.begin(), ids_.end(), e.target) == ids_.end()) {
      std::string ids;
      for (auto id : ids_) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
      return Error{"option --faults: motor ID " + std::to_string(e.target) +
                   ": the emulated rig has motor IDs " + ids};
    }
    if (!motor && (e.target < 0 || static_cast<std::size_t>(e.target) >= imus_.size()))
      return Error{"option --faults: IMU index " + std::to_string(e.target) + ": expected 0.." +
                   std::to_string(static_cast<long>(imus_.size()) - 1) +
                   (imus_.empty() ? " (the robot has no IMU)" : "")};
  }
  return Status::ok();
}

Status DigitalTwinDevices::startFaults(const DeviceFaults& faults) {
  if (Status s = checkFaults(faults); !s) return s;
  stopFaults();
  hw::VirtualBusFaultOptions bus;
  bus.seed = faults.seed;
  bus.corrupt_crc_probability = faults.bus_corrupt_crc;
  bus.drop_reply_probability = faults.bus_drop;
  bus.late_reply_probability = faults.bus_late;
  bus_->setFaults(bus);
  for (std::size_t k = 0; k < imus_.size(); ++k) {
    hw::VirtualBno055Faults f;
    f.seed = faults.seed + k;
    f.over_run_probability = faults.imu_over_run;
    f.drop_reply_probability = faults.imu_drop;
    imus_[k]->setFaults(f);
  }
  {
    const std::lock_guard lock(faults_mutex_);
    fired_.clear();
  }
  if (faults.events.empty()) return Status::ok();
  std::vector<DeviceFaultEvent> events = faults.events;
  std::stable_sort(
      events.begin(), events.end(), [](const auto& a, const auto& b) { return a.at_s < b.at_s; });
  const auto t0 = std::chrono::steady_clock::now();
  faults_thread_ = std::thread([this, events = std::move(events), t0] {
    std::unique_lock lock(faults_mutex_);
    for (const DeviceFaultEvent& e : events) {
      const auto at = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(e.at_s));
      if (faults_cv_.wait_until(lock, at, [this] { return faults_stop_; })) return;
      lock.unlock();
      fire(e);
      const double fired_at =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      lock.lock();
      fired_.push_back({e.kind, e.target, fired_at});
    }
  });
  return Status::ok();
}

std::vector<DeviceFaultEvent> DigitalTwinDevices::firedFaults() const {
  const std::lock_guard lock(faults_mutex_);
  return fired_;
}

std::vector<std::string> DigitalTwinDevices::realtimeNotes() const {
  if (!rt_notes_mutex_) return {};
  const std::lock_guard lock(*rt_notes_mutex_);
  return *rt_notes_;
}

DigitalTwinPaths DigitalTwinDevices::paths() const {
  DigitalTwinPaths p;
  p.bus = bus_->devicePath();
  for (const auto& imu : imus_) p.imus.push_back(imu->devicePath());
  return p;
}

Status DigitalTwinDevices::linkInto(const std::string& dir) const {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{"cannot create directory '" + dir + "': " + ec.message()};
  auto link = [&](const std::string& target, const std::string& name) -> Status {
    const fs::path path = fs::path(dir) / name;
    std::error_code e;
    fs::remove(path, e);
    fs::create_symlink(target, path, e);
    if (e) return Error{"cannot link '" + path.string() + "' -> '" + target + "': " + e.message()};
    return Status::ok();
  };
  const DigitalTwinPaths p = paths();
  if (Status s = link(p.bus, "dxl_bus"); !s) return s;
  for (std::size_t k = 0; k < p.imus.size(); ++k)
    if (Status s = link(p.imus[k], "imu_" + std::to_string(k)); !s) return s;
  return Status::ok();
}

std::size_t DigitalTwinDevices::unlinkFrom(const std::string& dir) const noexcept {
  namespace fs = std::filesystem;
  std::size_t removed = 0;
  const auto unlink = [&](const std::string& target, const std::string& name) {
    const fs::path path = fs::path(dir) / name;
    std::error_code e;
    if (fs::is_symlink(path, e) && fs::read_symlink(path, e) == fs::path(target) && !e &&
        fs::remove(path, e))
      ++removed;
  };
  const DigitalTwinPaths p = paths();
  unlink(p.bus, "dxl_bus");
  for (std::size_t k = 0; k < p.imus.size(); ++k) unlink(p.imus[k], "imu_" + std::to_string(k));
  return removed;
}

}  // namespace softshape::twin
