#include "softshape/rig/rig_start.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <utility>

#include "softshape/control/control_stack.hpp"

namespace softshape::rig {

Expected<StartedRig> startRig(const Model& model,
                              const control::ControllerParams& params,
                              const control::SetpointReference& reference,
                              const RigConfig& config,
                              Clock& clock,
                              RigStartFailure* failure) {
  const auto fail = [failure](RigStartFailure where, std::string message) -> Error {
    if (failure != nullptr) *failure = where;
    return Error{std::move(message)};
  };
  if (failure != nullptr) *failure = RigStartFailure::kNone;
  if (!(config.rate_hz >= 1.0 && config.rate_hz <= 1000.0))
    return fail(
        RigStartFailure::kInput,
        fmt::format(
            "{}: loop.rate: value {} Hz: expected 1 Hz .. 1000 Hz", config.source, config.rate_hz));
  control::ControlStackOptions so;
  so.period = 1.0 / config.rate_hz;
  auto stack = control::ControlStack::create(model, params, reference, so);
  if (!stack) return fail(RigStartFailure::kInput, "control stack: " + stack.error().message);

  StartedRig rig;
  auto bus_port = hw::PosixSerialPort::open(config.bus_port, config.bus_baud);
  if (!bus_port) return fail(RigStartFailure::kDevices, bus_port.error().message);
  rig.bus_port = std::move(*bus_port);
  std::vector<hw::SerialPort*> imu_ptrs;
  for (const auto& imu : config.imus) {
    auto p = hw::PosixSerialPort::open(imu.port, config.imu_baud);
    if (!p) return fail(RigStartFailure::kDevices, p.error().message);
    imu_ptrs.push_back(p->get());
    rig.imu_ports.push_back(std::move(*p));
  }
  if (auto lt = rig.bus_port->latencyTimerMs(); lt && *lt > 1)
    rig.warnings.push_back(fmt::format(
        "FTDI latency_timer of {} is {} ms (set it to 1, docs/rig.md)", config.bus_port, *lt));

  auto runner = RigRunner::create(model, std::move(*stack), config, *rig.bus_port, imu_ptrs, clock);
  if (!runner) return fail(RigStartFailure::kInput, runner.error().message);
  rig.runner = std::move(*runner);
  if (Status s = rig.runner->setup(); !s)
    return fail(RigStartFailure::kDevices, "rig setup: " + s.message());
  return rig;
}

Status checkLogPath(const std::string& path) {
  std::error_code ec;
  const bool existed = std::filesystem::exists(path, ec);
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (f == nullptr)
    return Error{fmt::format("log '{}': cannot be written ({})", path, std::strerror(errno))};
  std::fclose(f);
  if (!existed) std::filesystem::remove(path, ec);
  return Status::ok();
}

}  // namespace softshape::rig
