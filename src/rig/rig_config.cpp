// rig.yaml reader (rig_config.hpp; format reference docs/rig.md) on the project's one strict YAML
// reader (softshape/model/yaml_reader.hpp): every problem of the file is reported at once, one line
// "<file>:<line>:<col>: field '<path>': <what>: expected <what>"; duplicate and unknown keys are
// refused, integers must be integers, every physical quantity carries its unit and is
// range-checked.
#include "softshape/rig/rig_config.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "softshape/core/read_file.hpp"
#include "softshape/core/suggest.hpp"
#include "softshape/hw/bno055/bno055_protocol.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/model/yaml_reader.hpp"

namespace softshape::rig {

namespace {

using yaml_reader::boolean;
using yaml_reader::Bound;
using yaml_reader::Entry;
using yaml_reader::integer;
using yaml_reader::MapView;
using yaml_reader::quantityIn;
using yaml_reader::quantityNode;
using yaml_reader::Reader;
using yaml_reader::text;

constexpr int kMaxMotorId = 252;
constexpr double kQuaternionNormTolerance = 1e-3;
/// Return Delay Time(9) counts in steps of 2 µs, 0..254.
constexpr double kReturnDelayStep = 2e-6;
constexpr int kMaxReturnDelaySteps = 254;

/// Keys of the earlier rig format, whose number had no unit.
constexpr std::string_view kReplyTimeoutHint =
    "'reply_timeout' with a unit, e.g. 'reply_timeout: 3 ms' (the unit is in the value)";
constexpr std::string_view kImuReplyTimeoutHint =
    "'imu_reply_timeout' with a unit, e.g. 'imu_reply_timeout: 10 ms' (the unit is in the value)";
constexpr std::string_view kBendingMarginHint =
    "'bending_margin' with a unit, e.g. 'bending_margin: 0.1 rad' (the unit is in the value)";
constexpr std::string_view kElongationMarginHint =
    "'elongation_margin' with a unit, e.g. 'elongation_margin: 5 mm' (the unit is in the value)";
constexpr std::string_view kCurrentLimitHint =
    "'current_limit_lsb', the Current Limit(38) register in LSB of 2.69 mA, e.g. "
    "'current_limit_lsb: 648'";
constexpr std::string_view kSignHint =
    "no sign: the sign between device current and tendon pull is the robot file's "
    "motors[].direction (a rig file sets devices, not the physics)";

/// Index of `name` in `names`, or reported as "not a <kind> of robot '<robot>'".
std::optional<std::size_t> robotItem(Reader& reader,
                                     const Entry& entry,
                                     const std::string& path,
                                     const std::vector<std::string_view>& names,
                                     std::string_view kind,
                                     const std::string& robot) {
  const std::string& name = entry.value.Scalar();
  for (std::size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return j;
  std::string expectation =
      fmt::format("a {} of robot '{}' ({})", kind, robot, yaml_reader::join(names));
  if (const auto best = closestMatch(name, names))
    expectation += fmt::format(" (did you mean '{}'?)", *best);
  reader.failValue(entry.value, path, expectation);
  return std::nullopt;
}

/// [w, x, y, z], bare numbers of unit norm (within 1e-3), normalised.
std::optional<Quaternion> mountQuaternion(Reader& reader,
                                          const YAML::Node& node,
                                          const std::string& path) {
  if (!node.IsSequence() || node.size() != 4) {
    reader.failValue(node, path, "a unit quaternion [w, x, y, z]");
    return std::nullopt;
  }
  double w[4] = {0.0, 0.0, 0.0, 0.0};
  bool ok = true;
  for (std::size_t e = 0; e < 4; ++e) {
    const auto v = quantityNode(
        reader, node[e], fmt::format("{}[{}]", path, e), dims::kDimensionless, Bound::kAny);
    ok = ok && v.has_value();
    w[e] = v.value_or(0.0);
  }
  if (!ok) return std::nullopt;
  const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
  if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance)) {
    reader.failValue(node,
                     path,
                     fmt::format("a unit quaternion [w, x, y, z] (norm {:.6g}, allowed 1 +- {})",
                                 norm,
                                 kQuaternionNormTolerance));
    return std::nullopt;
  }
  return Quaternion(w[0], w[1], w[2], w[3]).normalized();
}

void parseBus(Reader& reader, const YAML::Node& node, RigConfig& cfg) {
  const MapView bus(
      reader,
      node,
      "bus",
      {"port", "baud", "return_delay_time", "current_limit_lsb", "fast_sync_read", "reply_timeout"},
      {{"reply_timeout_ms", kReplyTimeoutHint}, {"current_limit", kCurrentLimitHint}});
  if (!bus.valid()) return;
  if (auto v = text(reader, bus, "port", true)) cfg.bus_port = *v;
  if (auto v = integer(reader, bus, "baud", 9600, 4'500'000, false))
    cfg.bus_baud = static_cast<std::uint32_t>(*v);
  if (auto v = quantityIn(reader, bus, "return_delay_time", dims::kTime, "0 us", "508 us")) {
    const double steps = *v / kReturnDelayStep;
    const long rounded = std::lround(steps);
    if (std::abs(steps - static_cast<double>(rounded)) > 1e-6 || rounded > kMaxReturnDelaySteps) {
      reader.failValue(bus.find("return_delay_time")->value,
                       bus.childPath("return_delay_time"),
                       "a time in 0 us .. 508 us in steps of 2 us (the register's unit)");
    } else {
      cfg.return_delay_time = static_cast<std::uint8_t>(rounded);
    }
  }
  if (auto v = integer(reader, bus, "current_limit_lsb", 1, 648, false))
    cfg.current_limit_lsb = static_cast<std::uint16_t>(*v);
  if (auto v = boolean(reader, bus, "fast_sync_read", false)) cfg.fast_sync_read = *v;
  if (auto v = quantityIn(reader, bus, "reply_timeout", dims::kTime, "0.1 ms", "100 ms"))
    cfg.reply_timeout_ms = *v * 1e3;
}

void parseMotors(Reader& reader, const YAML::Node& node, const Model& model, RigConfig& cfg) {
  const std::string expectation =
      fmt::format("a list of {} {{name, id}}, one per robot motor", model.motors.size());
  if (!node.IsSequence() || node.size() == 0) {
    reader.failValue(node, "motors", expectation);
    return;
  }
  std::vector<std::string_view> names;
  for (const auto& m : model.motors) names.emplace_back(m.name);
  cfg.motors.resize(model.motors.size());
  std::vector<int> listed_at(model.motors.size(), -1);
  std::vector<int> id_at(kMaxMotorId + 1, -1);
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = fmt::format("motors[{}]", i);
    const MapView m(reader, node[i], path, {"name", "id"}, {{"sign", kSignHint}});
    if (!m.valid()) continue;
    std::optional<std::size_t> k;
    if (const Entry* e = m.lookup("name", true, "a motor name of the robot file");
        e != nullptr && e->value.IsScalar()) {
      k = robotItem(reader, *e, m.childPath("name"), names, "motor", model.name);
      if (k && listed_at[*k] >= 0) {
        reader.failValue(e->value,
                         m.childPath("name"),
                         fmt::format("each motor once (motors[{}])", listed_at[*k]));
        k.reset();
      }
    } else if (e != nullptr) {
      reader.failValue(e->value, m.childPath("name"), "a motor name of the robot file");
    }
    if (k) listed_at[*k] = static_cast<int>(i);
    // Without an id the robot file's motors[].id.
    std::optional<long long> id = integer(reader, m, "id", 0, kMaxMotorId, false);
    if (!id && m.find("id") == nullptr && k) id = model.motors[*k].id;
    if (!id || !k) continue;
    if (id_at[static_cast<std::size_t>(*id)] >= 0) {
      const Entry* e = m.find("id");
      reader.failValue(e != nullptr ? e->value : m.node(),
                       m.childPath("id"),
                       fmt::format("a bus ID not used by another motor (motors[{}] has ID {})",
                                   id_at[static_cast<std::size_t>(*id)],
                                   *id));
      continue;
    }
    id_at[static_cast<std::size_t>(*id)] = static_cast<int>(i);
    cfg.motors[*k] = {model.motors[*k].name, static_cast<std::uint8_t>(*id)};
  }
  for (std::size_t k = 0; k < listed_at.size(); ++k)
    if (listed_at[k] < 0)
      reader.fail(node.Mark(),
                  "motors",
                  fmt::format("robot motor '{}' is not listed", model.motors[k].name),
                  expectation);
}

void parseImus(Reader& reader, const YAML::Node& node, const Model& model, RigConfig& cfg) {
  const std::string expectation =
      fmt::format("a list of {} {{name, port, mount}}, one per robot IMU", model.imus.size());
  if (!node.IsSequence() || (node.size() == 0 && !model.imus.empty())) {
    reader.failValue(node, "imus", expectation);
    return;
  }
  std::vector<std::string_view> names;
  for (const auto& imu : model.imus) names.emplace_back(imu.name);
  cfg.imus.resize(model.imus.size());
  std::vector<int> listed_at(model.imus.size(), -1);
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = fmt::format("imus[{}]", i);
    const MapView m(reader, node[i], path, {"name", "port", "mount"});
    if (!m.valid()) continue;
    // The IMU's index in the robot, or none: a plain index, not std::optional (GCC 12 at -O3
    // reports the optional's payload as maybe uninitialised here, a false positive).
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    std::size_t k = kNone;
    if (const Entry* e = m.lookup("name", true, "an IMU name of the robot file");
        e != nullptr && e->value.IsScalar()) {
      if (const auto found = robotItem(reader, *e, m.childPath("name"), names, "IMU", model.name))
        k = *found;
      if (k != kNone && listed_at[k] >= 0) {
        reader.failValue(
            e->value, m.childPath("name"), fmt::format("each IMU once (imus[{}])", listed_at[k]));
        k = kNone;
      }
    } else if (e != nullptr) {
      reader.failValue(e->value, m.childPath("name"), "an IMU name of the robot file");
    }
    if (k != kNone) listed_at[k] = static_cast<int>(i);
    const auto port = text(reader, m, "port", true);
    std::optional<Quaternion> mount;
    if (const Entry* e = m.lookup("mount", false, "a unit quaternion [w, x, y, z]"))
      mount = mountQuaternion(reader, e->value, m.childPath("mount"));
    if (k != kNone && port) cfg.imus[k] = {model.imus[k].name, *port, mount};
  }
  for (std::size_t k = 0; k < listed_at.size(); ++k)
    if (listed_at[k] < 0)
      reader.fail(node.Mark(),
                  "imus",
                  fmt::format("robot IMU '{}' is not listed", model.imus[k].name),
                  expectation);
}

void parseLoop(Reader& reader, const YAML::Node& node, RigConfig& cfg) {
  const MapView loop(
      reader, node, "loop", {"rate", "sched_fifo_priority", "lock_memory", "imu_threads"});
  if (!loop.valid()) return;
  if (auto v = quantityIn(reader, loop, "rate", dims::kFrequency, "1 Hz", "1000 Hz"))
    cfg.rate_hz = *v;
  if (auto v = integer(reader, loop, "sched_fifo_priority", 0, 99, false))
    cfg.sched_fifo_priority = static_cast<int>(*v);
  if (auto v = boolean(reader, loop, "lock_memory", false)) cfg.lock_memory = *v;
  if (auto v = boolean(reader, loop, "imu_threads", false)) cfg.imu_threads = *v;
}

void parseSafety(Reader& reader, const YAML::Node& node, RigSafety& s) {
  const MapView safety(reader,
                       node,
                       "safety",
                       {"max_current",
                        "max_sensor_age",
                        "max_consecutive_bus_errors",
                        "ramp_down_ticks",
                        "bending_margin",
                        "elongation_margin"},
                       {{"workspace_margin_rad", kBendingMarginHint},
                        {"workspace_margin_m", kElongationMarginHint}});
  if (!safety.valid()) return;
  if (auto v = quantityIn(reader, safety, "max_current", dims::kCurrent, "0 A", "10 A"))
    s.max_current_a = *v;
  if (auto v = quantityIn(reader, safety, "max_sensor_age", dims::kTime, "1 ms", "10 s"))
    s.max_sensor_age_s = *v;
  if (auto v = integer(reader, safety, "max_consecutive_bus_errors", 0, 1000, false))
    s.max_consecutive_bus_errors = static_cast<std::uint32_t>(*v);
  if (auto v = integer(reader, safety, "ramp_down_ticks", 1, 10000, false))
    s.ramp_down_ticks = static_cast<std::uint32_t>(*v);
  if (auto v = quantityIn(reader, safety, "bending_margin", dims::kAngle, "0 rad", "3 rad"))
    s.workspace_margin_rad = *v;
  if (auto v = quantityIn(reader, safety, "elongation_margin", dims::kLength, "0 m", "1 m"))
    s.workspace_margin_m = *v;
}

}  // namespace

RigConfig defaultRigConfig(const Model& model,
                           const std::string& bus_port,
                           std::uint32_t bus_baud,
                           const std::vector<std::string>& imu_ports) {
  RigConfig c;
  c.source = "defaults";
  c.bus_port = bus_port;
  c.bus_baud = bus_baud;
  for (const auto& m : model.motors) c.motors.push_back({m.name, static_cast<std::uint8_t>(m.id)});
  const auto& imus = model.imus;
  for (std::size_t k = 0; k < imus.size(); ++k)
    c.imus.push_back({imus[k].name, k < imu_ports.size() ? imu_ports[k] : std::string{}, {}});
  return c;
}

RigConfig emulatedRigConfig(const Model& model,
                            const std::string& bus_port,
                            std::uint32_t bus_baud,
                            const std::vector<std::string>& imu_ports,
                            const EmulatedRigTiming& timing) {
  RigConfig c = defaultRigConfig(model, bus_port, bus_baud, imu_ports);
  c.source = "emulated rig";
  c.reply_timeout_ms = timing.usb_latency_ms + kEmulatedReplyMarginMs;
  // A quaternion read: the 4-byte read command and the 2-byte header + 8 data bytes of its reply,
  // 10 bits a byte (8N1).
  constexpr double kQuaternionReadBytes =
      4.0 + 2.0 + static_cast<double>(hw::bno055::kQuaternionSize);
  const double imu_wire_ms = 1e3 * 10.0 * kQuaternionReadBytes / static_cast<double>(c.imu_baud);
  c.imu_reply_timeout_ms = std::ceil(imu_wire_ms + timing.imu_latency_ms + kEmulatedReplyMarginMs);
  c.sched_fifo_priority = kEmulatedRigFifoPriority;
  c.safety.max_sensor_age_s = 0.5;
  c.safety.max_consecutive_bus_errors = 20;
  return c;
}

Expected<RigConfig> parseRigYaml(const std::string& yaml_text,
                                 const Model& model,
                                 const std::string& source) {
  Reader reader(source, yaml_reader::kConfigFileStyle);
  const std::optional<YAML::Node> root = yaml_reader::load(reader, yaml_text);
  if (!root) return reader.error();
  RigConfig cfg;
  cfg.source = source;
  const MapView top(reader,
                    *root,
                    "",
                    {"bus", "motors", "imus", "imu_reply_timeout", "loop", "safety"},
                    {{"imu_reply_timeout_ms", kImuReplyTimeoutHint}});
  if (!top.valid()) return reader.error();
  if (const Entry* e = top.lookup("bus", true, "a map with port and baud"))
    parseBus(reader, e->value, cfg);
  if (const Entry* e = top.lookup("motors", true, "a list of {name, id}, one per robot motor"))
    parseMotors(reader, e->value, model, cfg);
  if (const Entry* e = top.lookup(
          "imus", !model.imus.empty(), "a list of {name, port, mount}, one per robot IMU"))
    parseImus(reader, e->value, model, cfg);
  else if (model.imus.empty())
    cfg.imus.clear();
  if (auto v = quantityIn(reader, top, "imu_reply_timeout", dims::kTime, "1 ms", "1 s"))
    cfg.imu_reply_timeout_ms = *v * 1e3;
  if (const Entry* e = top.lookup(
          "loop", false, "a map with rate, sched_fifo_priority, lock_memory, imu_threads"))
    parseLoop(reader, e->value, cfg);
  if (const Entry* e = top.lookup("safety", false, "a map of safety limits"))
    parseSafety(reader, e->value, cfg.safety);
  if (!reader.ok()) return reader.error();
  return cfg;
}

Expected<RigConfig> loadRigFile(const std::string& path, const Model& model) {
  auto text = readFileBounded(path, kMaxYamlFileBytes, "rig file");
  if (!text) return text.error();
  return parseRigYaml(*text, model, path);
}

}  // namespace softshape::rig
