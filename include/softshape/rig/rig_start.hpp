#pragma once
// The one rig start-up of `softshape run` and of the experiment runner's rig backends: open the bus
// and IMU ports of a rig config, build the control stack, create the RigRunner on them and set the
// devices up (docs/rig.md). What a caller does around it (emulators, their start pose, the run
// itself) stays with the caller.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/core/clock.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"
#include "softshape/model/model.hpp"
#include "softshape/rig/rig_config.hpp"
#include "softshape/rig/rig_runner.hpp"

namespace softshape::rig {

/// A rig opened and set up by startRig(): its ports and the runner on them. The runner is declared
/// after the ports, so it is destroyed before them.
struct StartedRig {
  std::unique_ptr<hw::PosixSerialPort> bus_port;
  std::vector<std::unique_ptr<hw::PosixSerialPort>> imu_ports;
  std::unique_ptr<RigRunner> runner;
  /// Warnings of the start-up (an FTDI latency timer above 1 ms), one a line.
  std::vector<std::string> warnings;
};

/// Where a start-up failed: the input (the config, the controller, sizes) before any device was
/// touched, or the devices (a port that does not open, a device that does not answer or is wrong).
enum class RigStartFailure : std::uint8_t { kNone = 0, kInput, kDevices };

/// Opens config.bus_port (config.bus_baud) and every config.imus[k].port (config.imu_baud), builds
/// the ControlStack for `params` and `reference` at config.rate_hz, RigRunner::create and
/// RigRunner::setup. On success the motors hold torque with zero goal current, calibrated at the
/// straight start pose. On failure `failure` (when given) says where; every device that was set up
/// is left with torque off. `clock` must outlive the result.
[[nodiscard]] Expected<StartedRig> startRig(const Model& model,
                                            const control::ControllerParams& params,
                                            const control::SetpointReference& reference,
                                            const RigConfig& config,
                                            Clock& clock,
                                            RigStartFailure* failure = nullptr);

/// Whether a run log can be created at `path` (its folder exists and is writable), checked before
/// any device is touched; an existing file is left as it is, a new one is removed again.
[[nodiscard]] Status checkLogPath(const std::string& path);

}  // namespace softshape::rig
