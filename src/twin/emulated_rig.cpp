#include "softshape/twin/emulated_rig.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

namespace softshape::twin {

void EmulatedRig::release() {
  devices->robot().setFrozen(false);
  // Checked by startEmulatedRig: starting cannot fail.
  [[maybe_unused]] const Status s = devices->startFaults(faults);
}

Expected<EmulatedRig> startEmulatedRig(const Model& model,
                                       const Model& plant_model,
                                       const control::ControllerParams& params,
                                       const control::SetpointReference& reference,
                                       const EmulatedRigOptions& options,
                                       Clock& clock,
                                       rig::RigStartFailure* failure) {
  if (failure != nullptr) *failure = rig::RigStartFailure::kNone;
  DigitalTwinOptions o;
  o.bus.wire_baud = options.bus_baud;
  o.bus.usb_latency =
      std::chrono::nanoseconds(static_cast<std::int64_t>(options.timing.usb_latency_ms * 1e6));
  o.imu.reply_latency =
      std::chrono::nanoseconds(static_cast<std::int64_t>(options.timing.imu_latency_ms * 1e6));
  // The robot's state lags a reply by at most one integration slice: 1 ms, or half a tick above
  // 500 Hz.
  if (options.rate_hz > 0.0) o.robot.realtime_step_s = std::min(1e-3, 0.5 / options.rate_hz);
  o.start_frozen = true;  // the start pose stays exactly straight until release()
  o.sched_fifo_priority = options.sched_fifo_priority;
  EmulatedRig r;
  auto d = DigitalTwinDevices::create(plant_model, clock, o);
  if (!d) {
    if (failure != nullptr) *failure = rig::RigStartFailure::kDevices;
    return Error{"emulated rig: " + d.error().message};
  }
  r.devices = std::move(*d);
  if (Status s = r.devices->checkFaults(options.faults); !s) {
    if (failure != nullptr) *failure = rig::RigStartFailure::kInput;
    return Error{s.message()};
  }
  r.faults = options.faults;
  const DigitalTwinPaths paths = r.devices->paths();
  r.config = rig::emulatedRigConfig(model, paths.bus, options.bus_baud, paths.imus, options.timing);
  r.config.rate_hz = options.rate_hz;
  r.config.sched_fifo_priority = options.sched_fifo_priority;
  r.config.imu_threads = options.imu_threads;
  r.config.lock_memory = options.lock_memory;
  if (options.reply_timeout_ms) r.config.reply_timeout_ms = *options.reply_timeout_ms;
  if (options.imu_reply_timeout_ms) r.config.imu_reply_timeout_ms = *options.imu_reply_timeout_ms;
  auto started = rig::startRig(model, params, reference, r.config, clock, failure);
  if (!started) return started.error();
  r.started = std::move(*started);
  r.notes = r.devices->realtimeNotes();
  return r;
}

}  // namespace softshape::twin
