#pragma once
// DigitalTwinDevices: the emulated rig (docs/rig.md) — one VirtualDynamixelBus (an XH430-W350
// per robot motor) and one VirtualBno055 per robot IMU on pseudo-terminals, all driven by one
// SimulatedRobot, so the real drivers and wire protocols run end to end without hardware.

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "softshape/core/clock.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/hw/emulators/bno055_emulator.hpp"
#include "softshape/hw/emulators/virtual_dynamixel_bus.hpp"
#include "softshape/model/model.hpp"
#include "softshape/twin/device_faults.hpp"
#include "softshape/twin/simulated_robot.hpp"

namespace softshape::twin {

/// Options of the emulated rig.
struct DigitalTwinOptions {
  SimulatedRobotOptions robot{};
  /// Bus emulator options; `motors` empty = one XH430 per robot motor with the robot file's IDs
  /// and direction +1. `wire_baud` is the line rate clients must use.
  hw::VirtualDynamixelBusOptions bus{};
  /// BNO055 emulator options (one per IMU; the fault seed is offset by the IMU index).
  hw::VirtualBno055Config imu{};
  /// Start the robot frozen (time runs, state does not) until setFrozen(false) / release().
  bool start_frozen{false};
  /// SCHED_FIFO priority (1..99) of the bus emulator's thread, the BNO055 emulators and the
  /// robot's integration thread one below; 0 = the normal scheduler. The emulated rig gives the bus
  /// the loop's priority, so that a loaded machine delays the devices no more than the loop
  /// (docs/rig.md "The emulated rig").
  int sched_fifo_priority{0};
};

/// Device paths of a running emulated rig.
struct DigitalTwinPaths {
  std::string bus;                ///< the Dynamixel bus (Protocol 2.0), e.g. /dev/pts/5
  std::vector<std::string> imus;  ///< one BNO055 (UART) per robot IMU, in robot-file order
};

/// The emulators and their robot. The clock drives the BNO055 device time (fusion at 100 Hz, mode
/// switches); with robot.lockstep = false the robot integrates on its own thread with this clock
/// (SimulatedRobot::startRealTime: it must run by itself, e.g. SteadyClock) and everything runs
/// in real time.
class DigitalTwinDevices {
 public:
  /// Builds the robot and starts the emulators. `model` and `clock` must outlive the object.
  [[nodiscard]] static Expected<std::unique_ptr<DigitalTwinDevices>> create(
      const Model& model, Clock& clock, DigitalTwinOptions options = {});
  ~DigitalTwinDevices();
  DigitalTwinDevices(const DigitalTwinDevices&) = delete;
  DigitalTwinDevices& operator=(const DigitalTwinDevices&) = delete;
  DigitalTwinDevices(DigitalTwinDevices&&) = delete;
  DigitalTwinDevices& operator=(DigitalTwinDevices&&) = delete;

  [[nodiscard]] DigitalTwinPaths paths() const;
  [[nodiscard]] SimulatedRobot& robot() noexcept { return *robot_; }
  [[nodiscard]] hw::VirtualDynamixelBus& bus() noexcept { return *bus_; }
  [[nodiscard]] hw::VirtualBno055& imu(std::size_t k) noexcept { return *imus_.at(k); }
  [[nodiscard]] std::size_t imuCount() const noexcept { return imus_.size(); }
  /// Bus IDs of the emulated motors, in robot motor order.
  [[nodiscard]] const std::vector<std::uint8_t>& motorIds() const noexcept { return ids_; }
  /// Line rate of the bus [bit/s].
  [[nodiscard]] std::uint32_t busBaud() const noexcept { return bus_baud_; }

  /// Starts the faults: the per-reply probabilities from now on, and each timed event
  /// `event.at_s` seconds from now (on a thread of its own). Refuses, naming the item, an event
  /// whose motor ID or IMU index the rig does not have. Replaces faults started earlier.
  [[nodiscard]] Status startFaults(const DeviceFaults& faults);
  /// Whether startFaults(faults) would be accepted (every target exists), without starting them.
  [[nodiscard]] Status checkFaults(const DeviceFaults& faults) const;
  /// The timed events that have fired so far, with the time they fired [s since startFaults()].
  [[nodiscard]] std::vector<DeviceFaultEvent> firedFaults() const;
  /// What each emulator thread's real-time set-up gave (one line each; empty when
  /// sched_fifo_priority is 0).
  [[nodiscard]] std::vector<std::string> realtimeNotes() const;

  /// Creates symlinks `dir`/dxl_bus and `dir`/imu_<k> (replacing old links) to the device paths.
  [[nodiscard]] Status linkInto(const std::string& dir) const;
  /// Removes the links linkInto(dir) made, those that still point at this object's devices (a
  /// link another emulator has since replaced is left alone). Returns how many were removed.
  std::size_t unlinkFrom(const std::string& dir) const noexcept;

 private:
  DigitalTwinDevices() = default;
  std::unique_ptr<SimulatedRobot> robot_;
  std::unique_ptr<hw::VirtualDynamixelBus> bus_;
  std::vector<std::unique_ptr<hw::VirtualBno055>> imus_;
  void stopFaults() noexcept;
  void fire(const DeviceFaultEvent& event) noexcept;

  std::vector<std::uint8_t> ids_;
  std::uint32_t bus_baud_{0};
  std::shared_ptr<std::vector<std::string>> rt_notes_;  ///< shared with the thread-start hooks
  std::shared_ptr<std::mutex> rt_notes_mutex_;
  mutable std::mutex faults_mutex_;  ///< guards the three members below
  std::condition_variable faults_cv_;
  bool faults_stop_{false};
  std::vector<DeviceFaultEvent> fired_;
  std::thread faults_thread_;
};

}  // namespace softshape::twin
