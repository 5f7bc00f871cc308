#include "softshape/rig/rig_config.hpp"

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "softshape/core/suggest.hpp"

namespace softshape::rig {

namespace {

struct Ctx {
  std::string source;
  Error err(const std::string& field, const std::string& what) const {
    return Error{source + ": " + field + ": " + what};
  }
};

template <class T>
Expected<T> scalar(const Ctx& c, const YAML::Node& node, const std::string& field) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    return c.err(field,
                 "value '" + (node.IsScalar() ? node.Scalar() : std::string("<not a scalar>")) +
                     "': expected a number");
  }
}

Expected<std::string> text(const Ctx& c, const YAML::Node& node, const std::string& field) {
  if (!node || !node.IsScalar()) return c.err(field, "missing or not a string");
  return node.Scalar();
}

Expected<double> number(const Ctx& c,
                        const YAML::Node& parent,
                        const std::string& key,
                        const std::string& field,
                        double fallback,
                        double lo,
                        double hi) {
  const YAML::Node n = parent[key];
  if (!n) return fallback;
  auto v = scalar<double>(c, n, field);
  if (!v) return v.error();
  if (!std::isfinite(*v) || *v < lo || *v > hi)
    return c.err(field,
                 "value " + n.Scalar() + ": expected " + fmt::format("{:g} .. {:g}", lo, hi));
  return *v;
}

Expected<bool> boolean(const Ctx& c,
                       const YAML::Node& parent,
                       const std::string& key,
                       const std::string& field,
                       bool fallback) {
  const YAML::Node n = parent[key];
  if (!n) return fallback;
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    return c.err(field, "value '" + n.Scalar() + "': expected true or false");
  }
}

Status checkKeys(const Ctx& c,
                 const YAML::Node& map,
                 const std::string& where,
                 const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.contains(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      const std::vector<std::string> candidates(allowed.begin(), allowed.end());
      const auto best = closestMatch(key, candidates);
      return c.err(where + key,
                   "unknown key: expected one of " + list +
                       (best ? " (did you mean '" + *best + "'?)" : std::string()));
    }
  }
  return Status::ok();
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

Expected<RigConfig> parseRigYaml(const std::string& yaml_text,
                                 const Model& model,
                                 const std::string& source) {
  const Ctx c{source};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Error{source + ": YAML syntax error: " + e.what()};
  }
  if (!root || !root.IsMap()) return c.err("(top level)", "expected a mapping");
  if (Status s = checkKeys(
          c, root, "", {"bus", "motors", "imus", "imu_reply_timeout_ms", "loop", "safety"});
      !s)
    return Error{s.message()};

  RigConfig cfg;
  cfg.source = source;

  // bus
  const YAML::Node bus = root["bus"];
  if (!bus || !bus.IsMap()) return c.err("bus", "missing: expected a mapping with port and baud");
  if (Status s = checkKeys(c,
                           bus,
                           "bus.",
                           {"port",
                            "baud",
                            "return_delay_time",
                            "current_limit",
                            "fast_sync_read",
                            "reply_timeout_ms"});
      !s)
    return Error{s.message()};
  auto port = text(c, bus["port"], "bus.port");
  if (!port) return port.error();
  cfg.bus_port = *port;
  auto baud = number(c, bus, "baud", "bus.baud", 4'000'000, 9600, 4'500'000);
  if (!baud) return baud.error();
  cfg.bus_baud = static_cast<std::uint32_t>(*baud);
  auto rdt = number(c, bus, "return_delay_time", "bus.return_delay_time", 0, 0, 254);
  if (!rdt) return rdt.error();
  cfg.return_delay_time = static_cast<std::uint8_t>(*rdt);
  auto climit = number(c, bus, "current_limit", "bus.current_limit", 648, 1, 648);
  if (!climit) return climit.error();
  cfg.current_limit_lsb = static_cast<std::uint16_t>(*climit);
  auto fast = boolean(c, bus, "fast_sync_read", "bus.fast_sync_read", false);
  if (!fast) return fast.error();
  cfg.fast_sync_read = *fast;
  auto rto = number(c, bus, "reply_timeout_ms", "bus.reply_timeout_ms", 3.0, 0.1, 100.0);
  if (!rto) return rto.error();
  cfg.reply_timeout_ms = *rto;

  // motors: one entry per robot motor
  const auto& robot_motors = model.motors;
  const YAML::Node motors = root["motors"];
  if (!motors || !motors.IsSequence())
    return c.err("motors",
                 "missing: expected a list with one entry per robot motor (" +
                     std::to_string(robot_motors.size()) + ")");
  cfg.motors.resize(robot_motors.size());
  std::vector<bool> seen(robot_motors.size(), false);
  std::set<int> ids;
  for (std::size_t i = 0; i < motors.size(); ++i) {
    const std::string f = "motors[" + std::to_string(i) + "]";
    const YAML::Node m = motors[i];
    if (!m.IsMap()) return c.err(f, "expected a mapping {name, id}");
    if (m["sign"])
      return c.err(f + ".sign",
                   "not a rig setting: the sign between device current and tendon pull is the "
                   "robot file's motors[].direction (a rig file sets devices, not the physics)");
    if (Status s = checkKeys(c, m, f + ".", {"name", "id"}); !s) return Error{s.message()};
    auto name = text(c, m["name"], f + ".name");
    if (!name) return name.error();
    std::size_t k = robot_motors.size();
    for (std::size_t j = 0; j < robot_motors.size(); ++j)
      if (robot_motors[j].name == *name) k = j;
    if (k == robot_motors.size())
      return c.err(f + ".name", "value '" + *name + "': not a motor of robot '" + model.name + "'");
    if (seen[k]) return c.err(f + ".name", "value '" + *name + "': listed twice");
    seen[k] = true;
    auto id = number(c, m, "id", f + ".id", robot_motors[k].id, 0, 252);
    if (!id) return id.error();
    if (!ids.insert(static_cast<int>(*id)).second)
      return c.err(f + ".id", "value " + std::to_string(static_cast<int>(*id)) + ": duplicate ID");
    cfg.motors[k] = {*name, static_cast<std::uint8_t>(*id)};
  }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (!seen[k])
      return c.err("motors", "robot motor '" + robot_motors[k].name + "' is not listed");

  // imus
  const auto& robot_imus = model.imus;
  const YAML::Node imus = root["imus"];
  if (robot_imus.empty() && !imus) {
    // nothing
  } else {
    if (!imus || !imus.IsSequence())
      return c.err("imus",
                   "missing: expected a list with one entry per robot IMU (" +
                       std::to_string(robot_imus.size()) + ")");
    cfg.imus.resize(robot_imus.size());
    std::vector<bool> seen_imu(robot_imus.size(), false);
    for (std::size_t i = 0; i < imus.size(); ++i) {
      const std::string f = "imus[" + std::to_string(i) + "]";
      const YAML::Node m = imus[i];
      if (!m.IsMap()) return c.err(f, "expected a mapping {name, port, mount}");
      if (Status s = checkKeys(c, m, f + ".", {"name", "port", "mount"}); !s)
        return Error{s.message()};
      auto name = text(c, m["name"], f + ".name");
      if (!name) return name.error();
      std::size_t k = robot_imus.size();
      for (std::size_t j = 0; j < robot_imus.size(); ++j)
        if (robot_imus[j].name == *name) k = j;
      if (k == robot_imus.size())
        return c.err(f + ".name",
                     "value '" + *name + "': not an IMU of robot '" + model.name + "'");
      if (seen_imu[k]) return c.err(f + ".name", "value '" + *name + "': listed twice");
      seen_imu[k] = true;
      auto p = text(c, m["port"], f + ".port");
      if (!p) return p.error();
      RigImu imu{*name, *p, {}};
      if (const YAML::Node mount = m["mount"]) {
        if (!mount.IsSequence() || mount.size() != 4)
          return c.err(f + ".mount", "expected a quaternion [w, x, y, z]");
        double w[4];
        for (std::size_t e = 0; e < 4; ++e) {
          auto v = scalar<double>(c, mount[e], f + ".mount[" + std::to_string(e) + "]");
          if (!v) return v.error();
          w[e] = *v;
        }
        const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
        if (!(std::abs(norm - 1.0) < 1e-3))
          return c.err(f + ".mount",
                       "norm " + std::to_string(norm) + ": expected a unit quaternion");
        imu.mount = Quaternion(w[0], w[1], w[2], w[3]).normalized();
      }
      cfg.imus[k] = imu;
    }
    for (std::size_t k = 0; k < seen_imu.size(); ++k)
      if (!seen_imu[k])
        return c.err("imus", "robot IMU '" + robot_imus[k].name + "' is not listed");
  }

  auto imu_timeout =
      number(c, root, "imu_reply_timeout_ms", "imu_reply_timeout_ms", 10.0, 1.0, 1000.0);
  if (!imu_timeout) return imu_timeout.error();
  cfg.imu_reply_timeout_ms = *imu_timeout;

  // loop
  if (const YAML::Node loop = root["loop"]) {
    if (!loop.IsMap()) return c.err("loop", "expected a mapping");
    if (Status s = checkKeys(c, loop, "loop.", {"rate", "sched_fifo_priority", "lock_memory"}); !s)
      return Error{s.message()};
    auto rate = number(c, loop, "rate", "loop.rate", 100.0, 1.0, 1000.0);
    if (!rate) return rate.error();
    cfg.rate_hz = *rate;
    auto prio = number(c, loop, "sched_fifo_priority", "loop.sched_fifo_priority", 0, 0, 99);
    if (!prio) return prio.error();
    cfg.sched_fifo_priority = static_cast<int>(*prio);
    auto lock = boolean(c, loop, "lock_memory", "loop.lock_memory", false);
    if (!lock) return lock.error();
    cfg.lock_memory = *lock;
  }

  // safety
  if (const YAML::Node s = root["safety"]) {
    if (!s.IsMap()) return c.err("safety", "expected a mapping");
    if (Status st = checkKeys(c,
                              s,
                              "safety.",
                              {"max_current",
                               "max_sensor_age",
                               "max_consecutive_bus_errors",
                               "ramp_down_ticks",
                               "workspace_margin_rad",
                               "workspace_margin_m"});
        !st)
      return Error{st.message()};
    RigSafety& r = cfg.safety;
    auto a = number(c, s, "max_current", "safety.max_current [A]", 0.0, 0.0, 10.0);
    if (!a) return a.error();
    r.max_current_a = *a;
    auto age = number(c, s, "max_sensor_age", "safety.max_sensor_age [s]", 0.05, 1e-3, 10.0);
    if (!age) return age.error();
    r.max_sensor_age_s = *age;
    auto be =
        number(c, s, "max_consecutive_bus_errors", "safety.max_consecutive_bus_errors", 2, 0, 1000);
    if (!be) return be.error();
    r.max_consecutive_bus_errors = static_cast<std::uint32_t>(*be);
    auto rd = number(c, s, "ramp_down_ticks", "safety.ramp_down_ticks", 10, 1, 10000);
    if (!rd) return rd.error();
    r.ramp_down_ticks = static_cast<std::uint32_t>(*rd);
    auto mr = number(c, s, "workspace_margin_rad", "safety.workspace_margin_rad", 0.1, 0, 3.0);
    if (!mr) return mr.error();
    r.workspace_margin_rad = *mr;
    auto mm = number(c, s, "workspace_margin_m", "safety.workspace_margin_m", 0.005, 0, 1.0);
    if (!mm) return mm.error();
    r.workspace_margin_m = *mm;
  }
  return cfg;
}

Expected<RigConfig> loadRigFile(const std::string& path, const Model& model) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the rig file"};
  std::stringstream ss;
  ss << in.rdbuf();
  return parseRigYaml(ss.str(), model, path);
}

}  // namespace softshape::rig
