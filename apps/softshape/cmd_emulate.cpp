// `softshape emulate`: the emulated rig (virtual Dynamixel bus + virtual BNO055s on
// pseudo-terminals, driven by the simulated robot) until SIGINT/SIGTERM.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "softshape/rt/periodic_loop.hpp"
#include "softshape/twin/device_faults.hpp"
#include "softshape/twin/digital_twin_devices.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct EmulateArgs {
  std::string robot{"sv2"};
  std::string dir;
  std::uint32_t baud{4'000'000};
  std::vector<std::string> faults;
  double usb_latency_ms{0.0};
  double imu_latency_ms{0.0};
  int return_delay{250};
};

int failEmulate(const std::string& message) {
  std::fprintf(stderr, "softshape emulate: %s\n", message.c_str());
  return 2;
}

int runEmulate(const EmulateArgs& a) {
  auto model = loadModel(a.robot);
  if (!model) return failEmulate(model.error().message);
  twin::DigitalTwinOptions o;
  o.bus.wire_baud = a.baud;
  o.bus.usb_latency = std::chrono::microseconds(static_cast<std::int64_t>(a.usb_latency_ms * 1e3));
  o.imu.reply_latency =
      std::chrono::microseconds(static_cast<std::int64_t>(a.imu_latency_ms * 1e3));
  o.bus.initial_return_delay = static_cast<std::uint8_t>(a.return_delay);
  const auto faults = twin::parseDeviceFaults(a.faults);
  if (!faults) return failEmulate(faults.error().message);
  SteadyClock clock;
  auto devices = twin::DigitalTwinDevices::create(*model, clock, o);
  if (!devices) return failEmulate(devices.error().message);
  // Timed faults count from here: the emulator's start.
  if (Status s = (*devices)->startFaults(*faults); !s) return failEmulate(s.message());
  const auto paths = (*devices)->paths();
  std::printf("softshape emulate: robot %s, %zu XH430-W350 at %u bit/s, %zu BNO055 at 115200\n",
              model->name.c_str(),
              (*devices)->motorIds().size(),
              a.baud,
              paths.imus.size());
  std::printf("  dynamixel bus: %s (IDs", paths.bus.c_str());
  for (auto id : (*devices)->motorIds()) std::printf(" %u", id);
  std::printf(")\n");
  for (std::size_t k = 0; k < paths.imus.size(); ++k)
    std::printf("  imu %zu (%s): %s\n", k, model->imus[k].name.c_str(), paths.imus[k].c_str());
  // Signals are taken from here on, so that links once made are removed at the end.
  rt::ScopedStopSignals signals;
  if (!a.dir.empty()) {
    if (Status s = (*devices)->linkInto(a.dir); !s) return failEmulate(s.message());
    std::printf("  links in %s: dxl_bus, imu_0 .. imu_%zu\n", a.dir.c_str(), paths.imus.size() - 1);
  }
  std::printf("  running until Ctrl-C\n");
  std::fflush(stdout);
  // The robot advances whenever a device is read (emulator time since start).
  const auto t0 = std::chrono::steady_clock::now();
  while (rt::ScopedStopSignals::pendingSignal() == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto st = (*devices)->bus().stats();
  std::printf("softshape emulate: stopped after %.1f s; bus %llu requests, %llu replies\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              static_cast<unsigned long long>(st.requests),
              static_cast<unsigned long long>(st.replies));
  if (!a.dir.empty()) {
    const std::size_t removed = (*devices)->unlinkFrom(a.dir);
    std::printf("  removed %zu link%s from %s\n", removed, removed == 1 ? "" : "s", a.dir.c_str());
  }
  return 0;
}

void addEmulateCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EmulateArgs>();
  auto* cmd =
      app.add_subcommand("emulate", "Emulated rig (Dynamixel bus + BNO055s on pseudo-terminals)");
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv1_rig, sv2) or robot YAML file")
      ->capture_default_str();
  cmd->add_option("--dir", args->dir, "directory for symlinks dxl_bus, imu_0, ...");
  cmd->add_option("--baud", args->baud, "bus line rate [bit/s]")
      ->capture_default_str()
      ->check(integerIn(9600, 4'500'000, "bit/s"));
  cmd->add_option("--return-delay", args->return_delay, "initial Return Delay Time [2 µs], 0..254")
      ->capture_default_str()
      ->check(integerIn(0, 254, "[2 µs]"));
  cmd->add_option("--usb-latency-ms",
                  args->usb_latency_ms,
                  "extra delay per bus reply (USB latency) [ms], 0..1000")
      ->capture_default_str()
      ->check(numberIn(0.0, 1000.0, "ms"));
  cmd->add_option("--imu-latency-ms",
                  args->imu_latency_ms,
                  "extra delay per BNO055 reply (USB latency) [ms], 0..1000")
      ->capture_default_str()
      ->check(numberIn(0.0, 1000.0, "ms"));
  cmd->add_option("--faults",
                  args->faults,
                  std::string(twin::kDeviceFaultsSyntax) +
                      "; T counts from the emulator's start (docs/rig.md \"Faults\")");
  cmd->callback([args, &exit_code]() { exit_code = runEmulate(*args); });
}

const SubcommandRegistrar kRegistrar{70, addEmulateCommand};
}  // namespace
}  // namespace softshape::cli
