// `softshape emulate`: the emulated rig (virtual Dynamixel bus + virtual BNO055s on
// pseudo-terminals, driven by the simulated robot) until SIGINT/SIGTERM.
#include <CLI/CLI.hpp>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "softshape/hw/dynamixel/dynamixel_protocol.hpp"
#include "softshape/rt/periodic_loop.hpp"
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

/// Largest time of a timed fault (silent=ID@T, overload=ID@T) [s]: one day.
constexpr double kMaxFaultTimeS = 86400.0;

/// The whole of `text` as a finite number, or empty.
std::optional<double> parseFinite(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front())) != 0) return {};
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return {};
  return v;
}

/// The whole of `text` as a decimal integer without sign, or empty.
std::optional<std::uint64_t> parseUnsigned(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return {};
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (errno == ERANGE || end != text.c_str() + text.size()) return {};
  return static_cast<std::uint64_t>(v);
}

Error faultError(const std::string& item,
                 const std::string& what,
                 const std::string& value,
                 const std::string& expected) {
  return Error{"option --faults: item '" + item + "': " + what + " '" + value + "': expected " +
               expected};
}

/// Faults: crc=P, drop=P, late=P, imu-overrun=P (probabilities in 0..1), silent=ID@T and
/// overload=ID@T (motor ID 0..252, time 0..86400 s, "@T" optional: 0), seed=N (0..2^64-1).
Status applyFault(const std::string& item, twin::DigitalTwinOptions& o) {
  const auto eq = item.find('=');
  if (eq == std::string::npos)
    return Error{"option --faults: item '" + item + "': expected key=value"};
  const std::string key = item.substr(0, eq);
  const std::string value = item.substr(eq + 1);
  auto& f = o.bus.faults;
  double* probability = nullptr;
  if (key == "crc") {
    probability = &f.corrupt_crc_probability;
  } else if (key == "drop") {
    probability = &f.drop_reply_probability;
  } else if (key == "late") {
    probability = &f.late_reply_probability;
  } else if (key == "imu-overrun") {
    probability = &o.imu.faults.over_run_probability;
  }
  if (probability != nullptr) {
    const auto p = parseFinite(value);
    if (!p || *p < 0.0 || *p > 1.0)
      return faultError(item, key + " probability", value, "a number in 0..1");
    *probability = *p;
    return Status::ok();
  }
  if (key == "seed") {
    const auto seed = parseUnsigned(value);
    if (!seed) return faultError(item, "seed", value, "an integer in 0..18446744073709551615");
    f.seed = *seed;
    return Status::ok();
  }
  if (key == "silent" || key == "overload") {
    const auto at = value.find('@');
    const std::string id_text = value.substr(0, at);
    const std::string t_text = at == std::string::npos ? std::string("0") : value.substr(at + 1);
    const auto id = parseUnsigned(id_text);
    if (!id || *id > hw::dxl::kMaxId)
      return faultError(item, key + " motor ID", id_text, "an integer in 0..252");
    const auto t = parseFinite(t_text);
    if (!t || *t < 0.0 || *t > kMaxFaultTimeS)
      return faultError(item, key + " time", t_text, "a number of seconds in 0..86400");
    if (key == "silent") {
      f.silent_motor_id = static_cast<std::uint8_t>(*id);
      f.silent_after_s = *t;
    } else {
      f.overload_motor_id = static_cast<std::uint8_t>(*id);
      f.overload_after_s = *t;
    }
    return Status::ok();
  }
  return Error{"option --faults: key '" + key +
               "': expected crc, drop, late, seed, silent, overload or imu-overrun"};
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
  for (const auto& item : a.faults)
    if (Status s = applyFault(item, o); !s) return failEmulate(s.message());
  SteadyClock clock;
  auto devices = twin::DigitalTwinDevices::create(*model, clock, o);
  if (!devices) return failEmulate(devices.error().message);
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
  cmd->add_option("--robot", args->robot, "built-in robot (sv1, sv2) or robot YAML file")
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
                  "crc=P drop=P late=P imu-overrun=P (probabilities 0..1), silent=ID@T "
                  "overload=ID@T (ID 0..252, T 0..86400 s), seed=N");
  cmd->callback([args, &exit_code]() { exit_code = runEmulate(*args); });
}

const SubcommandRegistrar kRegistrar{70, addEmulateCommand};
}  // namespace
}  // namespace softshape::cli
