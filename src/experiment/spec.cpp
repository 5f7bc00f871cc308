// Experiment spec parser (YAML): the reader and key checks shared with the robot file reader
// (softshape/model/yaml_reader.hpp), with scalars converted by yaml-cpp.
#include "softshape/experiment/spec.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include "softshape/core/read_file.hpp"
#include "softshape/experiment/campaign.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/model/yaml_reader.hpp"

#include "builtin_specs.hpp"

namespace softshape::experiment {
namespace {

using yaml_reader::join;
using yaml_reader::MapView;
using yaml_reader::Reader;

/// Experiment specs: scalars shown in quotes, every problem listed, key typos get a suggestion.
constexpr yaml_reader::ReaderStyle kSpecStyle{.render = yaml_reader::renderBrief,
                                              .suggest_keys = true};

/// The scalar converted by yaml-cpp (its YAML 1.2 spellings: 0x10, .inf, yes/no, ...), or empty.
template <class T>
std::optional<T> scalarAs(const YAML::Node& node) {
  if (!node.IsScalar()) return std::nullopt;
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

enum class Bound { kAny, kPositive, kNonNegative };

std::string boundText(Bound bound) {
  switch (bound) {
    case Bound::kPositive:
      return "a finite number > 0";
    case Bound::kNonNegative:
      return "a finite number >= 0";
    case Bound::kAny:
      break;
  }
  return "a finite number";
}

bool readDouble(
    Reader& r, const YAML::Node& node, const std::string& path, Bound bound, double& out) {
  const auto v = scalarAs<double>(node);
  if (!v || !std::isfinite(*v) || (bound == Bound::kPositive && !(*v > 0.0)) ||
      (bound == Bound::kNonNegative && *v < 0.0)) {
    r.failValue(node, path, boundText(bound));
    return false;
  }
  out = *v;
  return true;
}

void optDouble(Reader& r, const MapView& m, std::string_view key, Bound bound, double& out) {
  const YAML::Node n = m.get(key, false, boundText(bound));
  if (n.IsDefined()) (void)readDouble(r, n, m.childPath(key), bound, out);
}

bool readInt(Reader& r, const YAML::Node& node, const std::string& path, int lo, int hi, int& out) {
  const auto v = scalarAs<long long>(node);
  if (!v || *v < lo || *v > hi) {
    r.failValue(node, path, fmt::format("an integer in [{}, {}]", lo, hi));
    return false;
  }
  out = static_cast<int>(*v);
  return true;
}

bool readBool(Reader& r, const YAML::Node& node, const std::string& path, bool& out) {
  const auto v = scalarAs<bool>(node);
  if (!v) {
    r.failValue(node, path, "true or false");
    return false;
  }
  out = *v;
  return true;
}

void optBool(Reader& r, const MapView& m, std::string_view key, bool& out) {
  const YAML::Node n = m.get(key, false, "true or false");
  if (n.IsDefined()) (void)readBool(r, n, m.childPath(key), out);
}

bool readString(Reader& r, const YAML::Node& node, const std::string& path, std::string& out) {
  if (!node.IsScalar() || node.Scalar().empty()) {
    r.failValue(node, path, "a non-empty string");
    return false;
  }
  out = node.Scalar();
  return true;
}

bool readChoice(Reader& r,
                const YAML::Node& node,
                const std::string& path,
                std::initializer_list<std::string_view> choices,
                std::string& out) {
  const std::vector<std::string_view> list(choices);
  if (!node.IsScalar() || std::find(list.begin(), list.end(), node.Scalar()) == list.end()) {
    r.failValue(node, path, fmt::format("one of {}", join(list)));
    return false;
  }
  out = node.Scalar();
  return true;
}

/// True when `node` is a non-empty list; reported ("a non-empty list of <what>") when not.
bool isNonEmptyList(Reader& r,
                    const YAML::Node& node,
                    const std::string& path,
                    std::string_view what) {
  if (node.IsSequence() && node.size() > 0) return true;
  r.failValue(node, path, fmt::format("a non-empty list of {}", what));
  return false;
}

/// A number or a list of numbers.
bool readVector(
    Reader& r, const YAML::Node& node, const std::string& path, Bound bound, VectorX& out) {
  if (node.IsScalar()) {
    double v = 0.0;
    if (!readDouble(r, node, path, bound, v)) return false;
    out = VectorX::Constant(1, v);
    return true;
  }
  if (!node.IsSequence() || node.size() == 0) {
    r.failValue(node, path, "a number or a non-empty list of numbers");
    return false;
  }
  out.resize(static_cast<Index>(node.size()));
  bool ok = true;
  for (std::size_t i = 0; i < node.size(); ++i) {
    double v = 0.0;
    ok = readDouble(r, node[i], fmt::format("{}[{}]", path, i), bound, v) && ok;
    out[static_cast<Index>(i)] = v;
  }
  return ok;
}

/// "<source>:<line>:<col>" of a node.
std::string where(const Reader& r, const YAML::Node& node) {
  return fmt::format("{}:{}:{}", r.source(), node.Mark().line + 1, node.Mark().column + 1);
}

constexpr std::string_view kDeadbandExpectation =
    "a half-width >= 0 [rad on Δx, Δy; m on δL]: one number or one per actuated coordinate";

/// A deadband: a half-width >= 0 or a list of them (one per actuated coordinate).
bool readDeadband(Reader& r, const YAML::Node& node, const std::string& path, VectorX& out) {
  const auto element = [&](const YAML::Node& n, const std::string& p, double& v) {
    const auto x = scalarAs<double>(n);
    if (!x || !std::isfinite(*x) || *x < 0.0) {
      r.failValue(n, p, "a half-width >= 0 [rad on Δx, Δy; m on δL]");
      return false;
    }
    v = *x;
    return true;
  };
  if (node.IsScalar()) {
    double v = 0.0;
    if (!element(node, path, v)) return false;
    out = VectorX::Constant(1, v);
    return true;
  }
  if (!node.IsSequence() || node.size() == 0) {
    r.failValue(node, path, kDeadbandExpectation);
    return false;
  }
  out.resize(static_cast<Index>(node.size()));
  bool ok = true;
  for (std::size_t i = 0; i < node.size(); ++i) {
    double v = 0.0;
    ok = element(node[i], fmt::format("{}[{}]", path, i), v) && ok;
    out[static_cast<Index>(i)] = v;
  }
  return ok;
}

void parseController(Reader& r,
                     const YAML::Node& node,
                     const std::string& path,
                     ControllerSpec& c) {
  const MapView m(r,
                  node,
                  path,
                  {"label",
                   "law",
                   "kp",
                   "kd",
                   "ki",
                   "p",
                   "deadband",
                   "reset_integral",
                   "gravity_compensation"});
  if (!m.valid()) return;
  const YAML::Node law = m.get("law", true, "a control law name");
  if (law.IsDefined()) {
    (void)readChoice(r,
                     law,
                     m.childPath("law"),
                     {"pd", "pid", "pdplus", "pidplus", "psatid-tanh", "psatid-poly"},
                     c.law);
  }
  const YAML::Node label = m.get("label", false, "a non-empty string");
  if (label.IsDefined())
    (void)readString(r, label, m.childPath("label"), c.label);
  else
    c.label = c.law;
  const YAML::Node kp = m.get("kp", true, "a number > 0 or a list of them");
  if (kp.IsDefined()) (void)readVector(r, kp, m.childPath("kp"), Bound::kPositive, c.kp);
  const YAML::Node kd = m.get("kd", true, "a number >= 0 or a list of them");
  if (kd.IsDefined()) (void)readVector(r, kd, m.childPath("kd"), Bound::kNonNegative, c.kd);
  const bool integral = c.law == "pid" || c.law == "pidplus" || c.law.rfind("psatid", 0) == 0;
  const YAML::Node ki = m.get("ki", integral, "a number > 0 or a list of them (integral laws)");
  if (ki.IsDefined()) {
    if (!integral) {
      r.failValue(
          ki, m.childPath("ki"), fmt::format("no ki for law '{}' (it has no integral)", c.law));
    } else {
      (void)readVector(r, ki, m.childPath("ki"), Bound::kPositive, c.ki);
    }
  }
  const YAML::Node p = m.get("p", false, "an integer >= 1");
  if (p.IsDefined()) {
    if (c.law != "psatid-poly")
      r.failValue(p, m.childPath("p"), "no p except for law 'psatid-poly'");
    else
      (void)readInt(r, p, m.childPath("p"), 1, 1000, c.p);
  }
  if (const YAML::Node d = m.get("deadband", false, kDeadbandExpectation); d.IsDefined()) {
    c.own_deadband = true;
    (void)readDeadband(r, d, m.childPath("deadband"), c.deadband);
    c.deadband_where = where(r, d);
  }
  if (const YAML::Node n = m.get("reset_integral", false, "true or false"); n.IsDefined()) {
    c.own_reset_integral = true;
    (void)readBool(r, n, m.childPath("reset_integral"), c.reset_integral);
  }
  optBool(r, m, "gravity_compensation", c.gravity_compensation);
}

/// `controller_defaults:` at `path` (of the document or of a variant).
void parseControllerDefaults(Reader& r,
                             const YAML::Node& node,
                             const std::string& path,
                             ControllerDefaults& d) {
  const MapView m(r, node, path, {"deadband", "reset_integral"});
  if (!m.valid()) return;
  if (const YAML::Node n = m.get("deadband", false, kDeadbandExpectation); n.IsDefined()) {
    VectorX v;
    if (readDeadband(r, n, m.childPath("deadband"), v)) d.deadband = v;
    d.deadband_field = m.childPath("deadband");
    d.deadband_where = where(r, n);
  }
  if (const YAML::Node n = m.get("reset_integral", false, "true or false"); n.IsDefined()) {
    bool v = false;
    if (readBool(r, n, m.childPath("reset_integral"), v)) d.reset_integral = v;
  }
}

/// Every controller that does not set a key itself takes it from `d` (or the built-in default).
void applyControllerDefaults(const ControllerDefaults& d,
                             std::vector<ControllerSpec>& controllers) {
  for (auto& c : controllers) {
    if (!c.own_deadband) c.deadband = d.deadband.value_or(VectorX());
    if (!c.own_reset_integral) c.reset_integral = d.reset_integral.value_or(false);
  }
}

/// The duration [s] a spec or variant may have: (0, kMaxDuration], after the last set-point, not
/// before the last snapshot. `node` holds it (for the message), `path` names it.
void checkDuration(Reader& r,
                   const YAML::Node& node,
                   const std::string& path,
                   double duration,
                   const ExperimentSpec& s) {
  if (duration > kMaxDuration) {
    r.failValue(node, path, fmt::format("a duration in (0, {:g}] s", kMaxDuration));
    return;
  }
  double last_time = 0.0;
  for (const auto& sp : s.reference) last_time = std::max(last_time, sp.time);
  if (!s.reference.empty() && duration <= last_time) {
    r.failValue(
        node, path, fmt::format("a duration > {} s (the last set-point's time)", last_time));
    return;
  }
  double last_snapshot = 0.0;
  for (const double t : s.snapshot_times) last_snapshot = std::max(last_snapshot, t);
  if (duration < last_snapshot)
    r.failValue(
        node, path, fmt::format("a duration >= {} s (the last of snapshot_times)", last_snapshot));
}

/// A variant name: it becomes part of a folder name.
bool validVariantName(const std::string& name) {
  if (name.empty() || name.size() > 40) return false;
  if (std::isalnum(static_cast<unsigned char>(name.front())) == 0) return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    const auto u = static_cast<unsigned char>(ch);
    return (std::islower(u) != 0) || (std::isdigit(u) != 0) || ch == '-' || ch == '_';
  });
}

/// `variants:` — a map from a name to overrides; checked against the parsed base spec `s`.
void parseVariants(Reader& r, const YAML::Node& node, ExperimentSpec& s) {
  if (!node.IsMap() || node.size() == 0) {
    r.failValue(node, "variants", "a map from a variant name to its overrides");
    return;
  }
  for (const auto& entry : node) {
    const YAML::Node key = entry.first;
    const std::string name = key.IsScalar() ? key.Scalar() : std::string();
    const std::string path = fmt::format("variants.{}", name);
    if (!validVariantName(name)) {
      r.fail(key.Mark(),
             "variants",
             fmt::format("variant name {}", yaml_reader::renderBrief(key)),
             "a name of at most 40 lower-case letters, digits, '-' and '_', starting with a "
             "letter or digit");
      continue;
    }
    if (std::any_of(s.variants.begin(), s.variants.end(), [&](const VariantSpec& v) {
          return v.name == name;
        })) {
      r.fail(key.Mark(), path, fmt::format("duplicate variant '{}'", name), "one entry per name");
      continue;
    }
    VariantSpec v;
    v.name = name;
    const MapView m(
        r, entry.second, path, {"duration", "control_rate", "control_path", "controller_defaults"});
    if (m.valid()) {
      if (const YAML::Node n = m.get("duration", false, "a duration [s]"); n.IsDefined()) {
        double d = 0.0;
        if (readDouble(r, n, m.childPath("duration"), Bound::kPositive, d)) {
          checkDuration(r, n, m.childPath("duration"), d, s);
          v.duration = d;
        }
      }
      if (const YAML::Node n = m.get("control_rate", false, "a rate [Hz]"); n.IsDefined()) {
        const auto rate = scalarAs<double>(n);
        if (!rate || !std::isfinite(*rate) || *rate < 1.0 || *rate > 10000.0)
          r.failValue(n, m.childPath("control_rate"), "a rate in [1, 10000] Hz");
        else
          v.control_rate = *rate;
      }
      if (const YAML::Node n = m.get("control_path", false, "torque or stack"); n.IsDefined()) {
        std::string p;
        if (readChoice(r, n, m.childPath("control_path"), {"torque", "stack"}, p))
          v.control_path = p == "stack" ? ControlPath::kStack : ControlPath::kTorque;
      }
      if (const YAML::Node n = m.get("controller_defaults", false, "a map"); n.IsDefined())
        parseControllerDefaults(r, n, m.childPath("controller_defaults"), v.controller_defaults);
    }
    s.variants.push_back(std::move(v));
  }
}

constexpr std::string_view kDistExpectation =
    "uniform {low, high}, normal {mean, std}, lognormal {median, sigma} or truncated_normal "
    "{mean, std, low, high}";

/// One factor entry {path, values} (grid, `axis` >= 0) or {path, dist, ...} (random).
void parseFactor(Reader& r,
                 const YAML::Node& node,
                 const std::string& path,
                 int axis,
                 const ExperimentSpec& s,
                 std::vector<FactorSpec>& out) {
  const MapView m(r,
                  node,
                  path,
                  axis >= 0 ? std::initializer_list<std::string_view>{"path", "values"}
                            : std::initializer_list<std::string_view>{
                                  "path", "dist", "low", "high", "mean", "std", "median", "sigma"});
  if (!m.valid()) return;
  FactorSpec f;
  f.axis = axis;
  if (auto p = m.get("path", true, "a field path"); p.IsDefined()) {
    if (readString(r, p, m.childPath("path"), f.path)) {
      f.where = where(r, p);
      f.field = m.childPath("path");
      auto target = resolveFactorPath(f.path, s);
      if (!target) r.failValue(p, m.childPath("path"), target.error().message);
      if (std::any_of(
              out.begin(), out.end(), [&](const FactorSpec& o) { return o.path == f.path; }))
        r.failValue(p, m.childPath("path"), "a path no other factor varies");
    }
  }
  if (axis >= 0) {
    if (auto v = m.get("values", true, "a non-empty list of numbers"); v.IsDefined()) {
      VectorX values;
      if (isNonEmptyList(r, v, m.childPath("values"), "numbers") &&
          readVector(r, v, m.childPath("values"), Bound::kAny, values))
        f.values.assign(values.data(), values.data() + values.size());
    }
    out.push_back(std::move(f));
    return;
  }
  std::string dist;
  if (auto d = m.get("dist", true, kDistExpectation); d.IsDefined())
    (void)readChoice(
        r, d, m.childPath("dist"), {"uniform", "normal", "lognormal", "truncated_normal"}, dist);
  const auto need = [&](std::string_view key, Bound bound, double& v) {
    if (auto n = m.get(key, true, boundText(bound)); n.IsDefined())
      (void)readDouble(r, n, m.childPath(key), bound, v);
  };
  if (dist == "uniform") {
    f.dist = Distribution::kUniform;
    need("low", Bound::kAny, f.low);
    need("high", Bound::kAny, f.high);
    if (!(f.high > f.low)) r.failValue(node["high"], m.childPath("high"), "high > low");
  } else if (dist == "normal" || dist == "truncated_normal") {
    f.dist = dist == "normal" ? Distribution::kNormal : Distribution::kTruncatedNormal;
    need("mean", Bound::kAny, f.mean);
    need("std", Bound::kNonNegative, f.std);
    if (f.dist == Distribution::kTruncatedNormal) {
      need("low", Bound::kAny, f.low);
      need("high", Bound::kAny, f.high);
      if (!(f.high > f.low)) r.failValue(node["high"], m.childPath("high"), "high > low");
      // Rejection sampling: the interval must hold a fair part of the mass.
      const double sd = std::max(f.std, 1e-300);
      const double mass = 0.5 * (std::erfc((f.low - f.mean) / (sd * std::sqrt(2.0))) -
                                 std::erfc((f.high - f.mean) / (sd * std::sqrt(2.0))));
      if (f.high > f.low && f.std > 0.0 && mass < 1e-3)
        r.failValue(
            node["low"],
            m.childPath("low"),
            fmt::format("an interval holding >= 0.1 % of N(mean, std²) (it holds {:.2g})", mass));
    }
  } else if (dist == "lognormal") {
    f.dist = Distribution::kLogNormal;
    need("median", Bound::kPositive, f.median);
    need("sigma", Bound::kNonNegative, f.sigma);
  }
  out.push_back(std::move(f));
}

/// `campaign: {grid: [...], random: [...], draws: N, criteria: {...}}`.
void parseCampaign(Reader& r, const YAML::Node& node, ExperimentSpec& s) {
  const MapView m(r, node, "campaign", {"grid", "random", "draws", "criteria"});
  if (!m.valid()) return;
  CampaignSpec& c = s.campaign;
  if (auto g = m.get("grid", false, "a list of axes"); g.IsDefined()) {
    if (isNonEmptyList(r, g, "campaign.grid", "axes ({path, values} or {zip: [...]})")) {
      for (std::size_t i = 0; i < g.size(); ++i) {
        const std::string path = fmt::format("campaign.grid[{}]", i);
        const int axis = static_cast<int>(c.axis_sizes.size());
        const std::size_t first = c.factors.size();
        if (g[i].IsMap() && g[i]["zip"].IsDefined()) {
          const MapView z(r, g[i], path, {"zip"});
          const YAML::Node list = z.get("zip", true, "a list of {path, values}");
          if (isNonEmptyList(r, list, path + ".zip", "{path, values}"))
            for (std::size_t k = 0; k < list.size(); ++k)
              parseFactor(r, list[k], fmt::format("{}.zip[{}]", path, k), axis, s, c.factors);
        } else {
          parseFactor(r, g[i], path, axis, s, c.factors);
        }
        const std::size_t size = c.factors.size() > first ? c.factors[first].values.size() : 0;
        for (std::size_t k = first; k < c.factors.size(); ++k)
          if (c.factors[k].values.size() != size)
            r.failValue(g[i],
                        path,
                        fmt::format("zipped lists of one length ({} values in the first, {} in "
                                    "'{}')",
                                    size,
                                    c.factors[k].values.size(),
                                    c.factors[k].path));
        c.axis_sizes.push_back(std::max<std::size_t>(size, 1));
      }
    }
  }
  if (auto n = m.get("random", false, "a list of {path, dist, ...}"); n.IsDefined()) {
    if (isNonEmptyList(r, n, "campaign.random", "{path, dist, ...}"))
      for (std::size_t i = 0; i < n.size(); ++i)
        parseFactor(r, n[i], fmt::format("campaign.random[{}]", i), -1, s, c.factors);
  }
  const bool random = std::any_of(
      c.factors.begin(), c.factors.end(), [](const FactorSpec& f) { return f.axis < 0; });
  if (auto n = m.get("draws", random, "an integer >= 1 (the Monte-Carlo draws)"); n.IsDefined()) {
    int draws = 0;
    if (readInt(r, n, "campaign.draws", 1, 100000000, draws)) {
      c.draws = static_cast<std::size_t>(draws);
      if (!random) r.failValue(n, "campaign.draws", "draws only with a 'random:' list");
    }
  }
  if (auto n = m.get("criteria", false, "a criteria map"); n.IsDefined()) {
    const MapView w(
        r, n, "campaign.criteria", {"steady_state_error", "overshoot", "settling_time", "settled"});
    CriteriaSpec k;
    optDouble(r, w, "steady_state_error", Bound::kNonNegative, k.steady_state_error);
    optDouble(r, w, "overshoot", Bound::kNonNegative, k.overshoot);
    optDouble(r, w, "settling_time", Bound::kPositive, k.settling_time);
    optBool(r, w, "settled", k.settled);
    c.criteria = k;
  }
}

ExperimentSpec parseDocument(Reader& r, const YAML::Node& root) {
  ExperimentSpec s;
  s.source = r.source();
  const MapView m(r,
                  root,
                  "",
                  {"id",
                   "title",
                   "robot",
                   "targets",
                   "reference",
                   "duration",
                   "control_rate",
                   "integrator",
                   "rtol",
                   "controllers",
                   "sweep",
                   "noise",
                   "mismatch",
                   "seed",
                   "metrics",
                   "snapshot_times",
                   "divergence_angle",
                   "control_path",
                   "motor_speed_limit",
                   "ideal_actuator",
                   "controller_defaults",
                   "campaign",
                   "variants"});
  if (!m.valid()) return s;
  if (auto n = m.get("id", true, "an experiment id"); n.IsDefined())
    (void)readString(r, n, "id", s.id);
  if (auto n = m.get("title", false, "a string"); n.IsDefined())
    (void)readString(r, n, "title", s.title);
  if (auto n = m.get("robot", true, "a built-in robot name or robot file"); n.IsDefined())
    (void)readString(r, n, "robot", s.robot);
  if (auto n = m.get("targets", false, "actuated or passive"); n.IsDefined()) {
    std::string t;
    if (readChoice(r, n, "targets", {"actuated", "passive"}, t))
      s.target_coordinates =
          t == "passive" ? TargetCoordinates::kPassive : TargetCoordinates::kActuated;
  }
  optDouble(r, m, "duration", Bound::kPositive, s.duration);
  if (s.duration > kMaxDuration)
    r.failValue(
        root["duration"], "duration", fmt::format("a duration in (0, {:g}] s", kMaxDuration));
  optDouble(r, m, "control_rate", Bound::kPositive, s.control_rate);
  if (s.control_rate > 0.0 && (s.control_rate < 1.0 || s.control_rate > 10000.0)) {
    r.failValue(root["control_rate"], "control_rate", "a rate in [1, 10000] Hz");
  }
  if (auto n = m.get("integrator", false, "an integrator name"); n.IsDefined())
    (void)readChoice(r,
                     n,
                     "integrator",
                     {"rosenbrock", "rosenbrock2", "sdirk", "cvode", "rk4", "implicit-euler"},
                     s.integrator);

  optDouble(r, m, "rtol", Bound::kPositive, s.rtol);
  if (s.rtol > 0.0 && (s.rtol < 1e-12 || s.rtol > 1e-1))
    r.failValue(root["rtol"], "rtol", "a relative tolerance in [1e-12, 0.1]");

  // Reference: list of {time, target}.
  if (auto n = m.get("reference", true, "a list of {time, target}"); n.IsDefined()) {
    if (isNonEmptyList(r, n, "reference", "{time, target}")) {
      for (std::size_t i = 0; i < n.size(); ++i) {
        const std::string path = fmt::format("reference[{}]", i);
        const MapView e(r, n[i], path, {"time", "target"});
        SetpointSpec sp;
        if (auto t = e.get("time", true, "a time [s] >= 0"); t.IsDefined()) {
          if (readDouble(r, t, e.childPath("time"), Bound::kNonNegative, sp.time)) {
            if (i == 0 && sp.time != 0.0)
              r.failValue(t, e.childPath("time"), "0 for the first set-point");
            if (i > 0 && !s.reference.empty() && !(sp.time > s.reference.back().time))
              r.failValue(
                  t,
                  e.childPath("time"),
                  fmt::format("a time > {} s (the previous set-point's)", s.reference.back().time));
          }
        }
        if (auto t = e.get("target", true, "a list of numbers"); t.IsDefined()) {
          (void)readVector(r, t, e.childPath("target"), Bound::kAny, sp.target);
          sp.where = fmt::format("{}:{}:{}", r.source(), t.Mark().line + 1, t.Mark().column + 1);
        }
        if (i > 0 && !s.reference.empty() &&
            sp.target.size() != s.reference.front().target.size() && sp.target.size() > 0)
          r.failValue(n[i]["target"],
                      e.childPath("target"),
                      fmt::format("{} entries like reference[0].target",
                                  s.reference.front().target.size()));
        s.reference.push_back(std::move(sp));
      }
      double last_time = 0.0;
      for (const auto& sp : s.reference) last_time = std::max(last_time, sp.time);
      if (!s.reference.empty() && s.duration <= last_time)
        r.failValue(root["duration"].IsDefined() ? root["duration"] : root,
                    "duration",
                    fmt::format("a duration > {} s (the last set-point's time)", last_time));
    }
  }

  if (auto n = m.get("controller_defaults", false, "a map"); n.IsDefined())
    parseControllerDefaults(r, n, "controller_defaults", s.controller_defaults);
  if (auto n = m.get("controllers", true, "a list of controllers"); n.IsDefined()) {
    if (isNonEmptyList(r, n, "controllers", "controllers")) {
      for (std::size_t i = 0; i < n.size(); ++i) {
        ControllerSpec c;
        parseController(r, n[i], fmt::format("controllers[{}]", i), c);
        s.controllers.push_back(std::move(c));
      }
    }
  }
  applyControllerDefaults(s.controller_defaults, s.controllers);

  if (auto n = m.get("sweep", false, "a sweep map"); n.IsDefined()) {
    const MapView w(r, n, "sweep", {"kind", "levels", "goals", "p"});
    std::string kind;
    if (auto k = w.get("kind", true, "kp, ki, goal or p");
        k.IsDefined() && readChoice(r, k, "sweep.kind", {"none", "kp", "ki", "goal", "p"}, kind)) {
      s.sweep.kind = kind == "kp"     ? SweepKind::kProportional
                     : kind == "ki"   ? SweepKind::kIntegral
                     : kind == "goal" ? SweepKind::kGoal
                     : kind == "p"    ? SweepKind::kExponent
                                      : SweepKind::kNone;
    }
    if (s.sweep.kind == SweepKind::kProportional || s.sweep.kind == SweepKind::kIntegral) {
      if (auto l = w.get("levels", true, "a list of relative changes in (-1, 10]"); l.IsDefined()) {
        VectorX v;
        if (readVector(r, l, "sweep.levels", Bound::kAny, v)) {
          for (Index i = 0; i < v.size(); ++i) {
            if (!(v[i] > -1.0 && v[i] <= 10.0))
              r.failValue(l.IsSequence() ? l[static_cast<std::size_t>(i)] : l,
                          fmt::format("sweep.levels[{}]", i),
                          "a relative change in (-1, 10] (-0.2 = -20 %)");
            s.sweep.levels.push_back(v[i]);
          }
        }
      }
    } else if (s.sweep.kind == SweepKind::kGoal) {
      if (auto g = w.get("goals", true, "a list of targets"); g.IsDefined()) {
        if (isNonEmptyList(r, g, "sweep.goals", "targets")) {
          for (std::size_t i = 0; i < g.size(); ++i) {
            VectorX v;
            const std::string path = fmt::format("sweep.goals[{}]", i);
            if (readVector(r, g[i], path, Bound::kAny, v)) {
              if (!s.reference.empty() && v.size() != s.reference.front().target.size())
                r.failValue(g[i],
                            path,
                            fmt::format("{} entries like reference[0].target",
                                        s.reference.front().target.size()));
              s.sweep.goals.push_back(v);
            }
          }
          if (s.reference.size() > 1)
            r.failValue(g, "sweep.goals", "a single-set-point reference for a goal sweep");
        }
      }
    } else if (s.sweep.kind == SweepKind::kExponent) {
      if (auto p = w.get("p", true, "a list of integers >= 1"); p.IsDefined()) {
        if (isNonEmptyList(r, p, "sweep.p", "integers >= 1")) {
          for (std::size_t i = 0; i < p.size(); ++i) {
            int v = 0;
            if (readInt(r, p[i], fmt::format("sweep.p[{}]", i), 1, 1000, v))
              s.sweep.p_values.push_back(v);
          }
        }
        for (std::size_t i = 0; i < s.controllers.size(); ++i)
          if (s.controllers[i].law != "psatid-poly")
            r.failValue(n["kind"],
                        "sweep.kind",
                        fmt::format("only psatid-poly controllers for a p sweep (controllers[{}] "
                                    "is '{}')",
                                    i,
                                    s.controllers[i].law));
      }
    }
    if (s.sweep.kind == SweepKind::kIntegral) {
      for (std::size_t i = 0; i < s.controllers.size(); ++i)
        if (s.controllers[i].ki.size() == 0 && !s.controllers[i].law.empty())
          r.failValue(n["kind"],
                      "sweep.kind",
                      fmt::format("controllers with an integral for a ki sweep (controllers[{}] "
                                  "is '{}')",
                                  i,
                                  s.controllers[i].law));
    }
  }

  if (auto n = m.get("noise", false, "a noise map"); n.IsDefined()) {
    const MapView w(
        r, n, "noise", {"angle_std", "length_std", "angle_rate_std", "length_rate_std"});
    optDouble(r, w, "angle_std", Bound::kNonNegative, s.noise.angle_std);
    optDouble(r, w, "length_std", Bound::kNonNegative, s.noise.length_std);
    optDouble(r, w, "angle_rate_std", Bound::kNonNegative, s.noise.angle_rate_std);
    optDouble(r, w, "length_rate_std", Bound::kNonNegative, s.noise.length_rate_std);
  }
  if (auto n = m.get("mismatch", false, "a mismatch map"); n.IsDefined()) {
    const MapView w(r,
                    n,
                    "mismatch",
                    {"stiffness_scale", "damping_scale", "mass_scale", "tendon_offset_scale"});
    optDouble(r, w, "stiffness_scale", Bound::kPositive, s.mismatch.stiffness_scale);
    optDouble(r, w, "damping_scale", Bound::kPositive, s.mismatch.damping_scale);
    optDouble(r, w, "mass_scale", Bound::kPositive, s.mismatch.mass_scale);
    optDouble(r, w, "tendon_offset_scale", Bound::kPositive, s.mismatch.tendon_offset_scale);
  }
  if (auto n = m.get("seed", false, "an unsigned integer"); n.IsDefined()) {
    if (const auto seed = scalarAs<std::uint64_t>(n))
      s.seed = *seed;
    else
      r.failValue(n, "seed", "an unsigned 64-bit integer");
  }
  if (auto n = m.get("metrics", false, "a metrics map"); n.IsDefined()) {
    const MapView w(r,
                    n,
                    "metrics",
                    {"band_fraction",
                     "angle_floor",
                     "length_floor",
                     "steady_state_fraction",
                     "settle_at_target",
                     "peak_is_settling",
                     "coordinates"});
    optDouble(r, w, "band_fraction", Bound::kPositive, s.metrics.band_fraction);
    optDouble(r, w, "angle_floor", Bound::kNonNegative, s.metrics.angle_floor);
    optDouble(r, w, "length_floor", Bound::kNonNegative, s.metrics.length_floor);
    optDouble(r, w, "steady_state_fraction", Bound::kPositive, s.metrics.steady_state_fraction);
    if (s.metrics.steady_state_fraction > 1.0)
      r.failValue(
          n["steady_state_fraction"], "metrics.steady_state_fraction", "a fraction in (0, 1]");
    if (s.metrics.band_fraction >= 1.0)
      r.failValue(n["band_fraction"], "metrics.band_fraction", "a fraction in (0, 1)");
    optBool(r, w, "settle_at_target", s.metrics.settle_at_target);
    optBool(r, w, "peak_is_settling", s.metrics.peak_is_settling);
    if (auto c = w.get("coordinates", false, "bending or all"); c.IsDefined()) {
      std::string v;
      if (readChoice(r, c, "metrics.coordinates", {"bending", "all"}, v))
        s.metrics.coordinates = v == "all" ? MetricCoordinates::kAll : MetricCoordinates::kBending;
    }
  }
  if (auto n = m.get("snapshot_times", false, "a list of times [s]"); n.IsDefined()) {
    VectorX v;
    if (readVector(r, n, "snapshot_times", Bound::kNonNegative, v))
      for (Index i = 0; i < v.size(); ++i) {
        if (v[i] > s.duration)
          r.failValue(n[static_cast<std::size_t>(i)],
                      fmt::format("snapshot_times[{}]", i),
                      fmt::format("a time in [0, {}] s (the duration)", s.duration));
        s.snapshot_times.push_back(v[i]);
      }
  }
  optDouble(r, m, "divergence_angle", Bound::kPositive, s.divergence_angle);
  if (auto n = m.get("control_path", false, "torque or stack"); n.IsDefined()) {
    std::string v;
    if (readChoice(r, n, "control_path", {"torque", "stack"}, v))
      s.control_path = v == "stack" ? ControlPath::kStack : ControlPath::kTorque;
  }
  optBool(r, m, "motor_speed_limit", s.motor_speed_limit);
  optBool(r, m, "ideal_actuator", s.ideal_actuator);
  if (auto n = m.get("campaign", false, "a campaign map"); n.IsDefined()) {
    parseCampaign(r, n, s);
    if (s.sweep.kind != SweepKind::kNone)
      r.failValue(n, "campaign", "no campaign with a sweep (vary the field by path instead)");
  }
  // Last: a variant's values are checked against the base spec's reference and snapshots.
  if (auto n = m.get("variants", false, "a map of variants"); n.IsDefined()) parseVariants(r, n, s);
  return s;
}

}  // namespace

Status checkSpecForModel(const ExperimentSpec& spec, const Model& model) {
  const bool passive = spec.target_coordinates == TargetCoordinates::kPassive;
  const auto& indices = passive ? model.unactuated_indices : model.actuated_indices;
  std::string names;
  for (const int k : indices) names += (names.empty() ? "" : ", ") + model.coordinateName(k);
  const auto expected = fmt::format("{} entr{} ({} of {}{})",
                                    indices.size(),
                                    indices.size() == 1 ? "y" : "ies",
                                    names.empty() ? std::string("none") : names,
                                    model.name,
                                    passive ? ", targets: passive" : "");
  std::string errors;
  const auto check = [&](const VectorX& target, const std::string& where, const std::string& path) {
    if (static_cast<std::size_t>(target.size()) == indices.size()) return;
    if (!errors.empty()) errors += '\n';
    errors += fmt::format("{}: field '{}': {} entries: expected {}",
                          where.empty() ? spec.source : where,
                          path,
                          target.size(),
                          expected);
  };
  for (std::size_t i = 0; i < spec.reference.size(); ++i)
    check(
        spec.reference[i].target, spec.reference[i].where, fmt::format("reference[{}].target", i));
  if (spec.sweep.kind == SweepKind::kGoal)
    for (std::size_t i = 0; i < spec.sweep.goals.size(); ++i)
      check(spec.sweep.goals[i], std::string(), fmt::format("sweep.goals[{}]", i));
  // Deadbands act on the controller's coordinates, the actuated ones: one value or one each.
  std::string actuated;
  for (const int k : model.actuated_indices)
    actuated += (actuated.empty() ? "" : ", ") + model.coordinateName(k);
  const auto checkDeadband =
      [&](const VectorX& band, const std::string& at, const std::string& path) {
        const auto n = static_cast<std::size_t>(band.size());
        if (n == 1 || n == model.actuated_indices.size()) return;
        if (!errors.empty()) errors += '\n';
        errors += fmt::format("{}: field '{}': {} entries: expected 1 or {} ({} of {})",
                              at.empty() ? spec.source : at,
                              path,
                              n,
                              model.actuated_indices.size(),
                              actuated,
                              model.name);
      };
  for (std::size_t i = 0; i < spec.controllers.size(); ++i)
    if (spec.controllers[i].own_deadband)
      checkDeadband(spec.controllers[i].deadband,
                    spec.controllers[i].deadband_where,
                    fmt::format("controllers[{}].deadband", i));
  const auto checkDefaults = [&](const ControllerDefaults& d) {
    if (d.deadband) checkDeadband(*d.deadband, d.deadband_where, d.deadband_field);
  };
  // The spec's defaults (a selected variant's among them) and every declared variant's.
  checkDefaults(spec.controller_defaults);
  for (const auto& v : spec.variants)
    if (v.controller_defaults.deadband_field != spec.controller_defaults.deadband_field)
      checkDefaults(v.controller_defaults);
  if (!errors.empty()) return Error{errors};
  return {};
}

Expected<ExperimentSpec> selectVariant(const ExperimentSpec& spec, const std::string& name) {
  const auto v = std::find_if(spec.variants.begin(),
                              spec.variants.end(),
                              [&](const VariantSpec& candidate) { return candidate.name == name; });
  if (v == spec.variants.end()) {
    if (spec.variants.empty())
      return Error{
          fmt::format("{}: variant '{}': the spec declares no variants (no 'variants:' map)",
                      spec.source,
                      name)};
    std::vector<std::string_view> names;
    for (const auto& candidate : spec.variants) names.emplace_back(candidate.name);
    return Error{
        fmt::format("{}: variant '{}': expected one of {} (the variants the spec declares)",
                    spec.source,
                    name,
                    join(names))};
  }
  ExperimentSpec out = spec;
  out.variant = name;
  if (v->duration) out.duration = *v->duration;
  if (v->control_rate) out.control_rate = *v->control_rate;
  if (v->control_path) out.control_path = *v->control_path;
  const ControllerDefaults& d = v->controller_defaults;
  if (d.deadband) {
    out.controller_defaults.deadband = d.deadband;
    out.controller_defaults.deadband_field = d.deadband_field;
    out.controller_defaults.deadband_where = d.deadband_where;
  }
  if (d.reset_integral) out.controller_defaults.reset_integral = d.reset_integral;
  applyControllerDefaults(out.controller_defaults, out.controllers);
  return out;
}

const char* toString(Distribution dist) noexcept {
  switch (dist) {
    case Distribution::kUniform:
      return "uniform";
    case Distribution::kNormal:
      return "normal";
    case Distribution::kLogNormal:
      return "lognormal";
    case Distribution::kTruncatedNormal:
      return "truncated_normal";
  }
  return "?";
}

std::size_t CampaignSpec::scenarios() const {
  std::size_t n = 1;
  for (const std::size_t a : axis_sizes) n *= a;
  return n * std::max<std::size_t>(draws, 1);
}

const char* toString(SweepKind kind) noexcept {
  switch (kind) {
    case SweepKind::kNone:
      return "none";
    case SweepKind::kProportional:
      return "kp";
    case SweepKind::kIntegral:
      return "ki";
    case SweepKind::kGoal:
      return "goal";
    case SweepKind::kExponent:
      return "p";
  }
  return "?";
}

std::size_t SweepSpec::size() const {
  switch (kind) {
    case SweepKind::kNone:
      return 1;
    case SweepKind::kProportional:
    case SweepKind::kIntegral:
      return levels.size();
    case SweepKind::kGoal:
      return goals.size();
    case SweepKind::kExponent:
      return p_values.size();
  }
  return 1;
}

Expected<ExperimentSpec> parseExperimentYaml(const std::string& text, const std::string& source) {
  Reader reader(source, kSpecStyle);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    reader.fail(e.mark, "", "YAML syntax error (" + e.msg + ")", "valid YAML");
    return reader.error();
  }
  ExperimentSpec spec = parseDocument(reader, root);
  if (!reader.ok()) return reader.error();
  return spec;
}

Expected<ExperimentSpec> parseExperimentFile(const std::string& path) {
  auto text = readFileBounded(path, kMaxYamlFileBytes, "experiment file");
  if (!text) return text.error();
  auto spec = parseExperimentYaml(*text, path);
  if (!spec) return spec;
  // A robot that is not a built-in name is a file; a relative one is relative to the spec's folder.
  if (!builtinRobotYaml(spec->robot)) {
    const std::filesystem::path robot(spec->robot);
    if (robot.is_relative())
      spec->robot = (std::filesystem::path(path).parent_path() / robot).lexically_normal().string();
  }
  return spec;
}

const char* toString(ExperimentBackend backend) noexcept {
  switch (backend) {
    case ExperimentBackend::kSim:
      return "sim";
    case ExperimentBackend::kVirtual:
      return "virtual";
    case ExperimentBackend::kDevices:
      return "devices";
  }
  return "?";
}

Expected<ExperimentBackend> experimentBackendFromName(const std::string& name) {
  if (name == "sim") return ExperimentBackend::kSim;
  if (name == "virtual") return ExperimentBackend::kVirtual;
  if (name == "devices") return ExperimentBackend::kDevices;
  return Error{"backend '" + name + "': expected sim, virtual or devices"};
}

const std::vector<std::string>& builtinExperimentIds() {
  static const std::vector<std::string> kIds{"SI", "M2D", "M3D", "MG", "VP", "VI", "Vp"};
  return kIds;
}

Expected<std::string> builtinExperimentText(const std::string& id, int model) {
  const auto& ids = builtinExperimentIds();
  if (std::find(ids.begin(), ids.end(), id) == ids.end())
    return Error{fmt::format("experiment '{}': expected one of SI, M2D, M3D, MG, VP, VI, Vp", id)};
  if (model != 1 && model != 2)
    return Error{fmt::format("experiment model {}: expected 1 (M1, SV1) or 2 (M2, SV2)", model)};
  std::string stem = id == "Vp" ? std::string("vsmallp") : id;
  std::transform(stem.begin(), stem.end(), stem.begin(), [](unsigned char ch) {
    return static_cast<char>(std::tolower(ch));
  });
  const std::string name = fmt::format("m{}_{}", model, stem);
  for (const auto& entry : builtinSpecFiles()) {
    if (entry.name == name) return std::string(entry.text);
  }
  return Error{
      fmt::format("experiment '{}' has no built-in spec for M{} ({}.yaml)", id, model, name)};
}

Expected<ExperimentSpec> builtinExperiment(const std::string& id, int model) {
  auto text = builtinExperimentText(id, model);
  if (!text) return text.error();
  std::string stem = id == "Vp" ? std::string("vsmallp") : id;
  std::transform(stem.begin(), stem.end(), stem.begin(), [](unsigned char ch) {
    return static_cast<char>(std::tolower(ch));
  });
  return parseExperimentYaml(*text, fmt::format("experiments/m{}_{}.yaml", model, stem));
}

}  // namespace softshape::experiment
