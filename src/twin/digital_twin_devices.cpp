#include "softshape/twin/digital_twin_devices.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <unistd.h>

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

  hw::VirtualDynamixelBusOptions bus = options.bus;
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
    auto imu =
        hw::VirtualBno055::create(clock, hw::plantOrientationSource(*d->robot_, k, start), cfg);
    if (!imu) return Error{"digital twin: IMU " + std::to_string(k) + ": " + imu.error().message};
    d->imus_.push_back(std::move(*imu));
  }
  return d;
}

DigitalTwinDevices::~DigitalTwinDevices() {
  // Emulator threads use the robot: stop them first.
  imus_.clear();
  bus_.reset();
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
