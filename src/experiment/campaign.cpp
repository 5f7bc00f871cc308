// Campaigns: factor paths and draws, case records, fingerprints, campaign tables, the journal and
// the merge of shard folders (campaign.hpp).
#include "softshape/experiment/campaign.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <unistd.h>

#include <yaml-cpp/yaml.h>

#include "softshape/core/read_file.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/model/yaml_reader.hpp"

namespace softshape::experiment {
namespace {

constexpr std::string_view kSpecScalars[] = {"duration",
                                             "control_rate",
                                             "rtol",
                                             "divergence_angle",
                                             "noise.angle_std",
                                             "noise.length_std",
                                             "noise.angle_rate_std",
                                             "noise.length_rate_std",
                                             "mismatch.stiffness_scale",
                                             "mismatch.damping_scale",
                                             "mismatch.mass_scale",
                                             "mismatch.tendon_offset_scale"};

std::string vocabulary(const ExperimentSpec& spec) {
  std::string v;
  for (const auto s : kSpecScalars) v += std::string(s) + ", ";
  const std::size_t nc = spec.controllers.size();
  v += fmt::format(
      "controllers[{}].kp|kd|ki|deadband|p (or [*] for every controller; kp[j] for one "
      "coordinate), ",
      nc > 1 ? fmt::format("0..{}", nc - 1) : std::string("0"));
  const std::size_t nr = spec.reference.size();
  v += fmt::format("reference[{}].target[j], ",
                   nr > 1 ? fmt::format("0..{}", nr - 1) : std::string("0"));
  v += "plant.<robot file field> (the simulated robot only), robot.<robot file field> (plant and "
       "controller model)";
  return v;
}

/// "name[3]" → ("name", 3); "name[*]" → ("name", -2); "name" → ("name", -1); bad index → nullopt.
std::optional<std::pair<std::string, int>> splitIndex(const std::string& part) {
  const auto open = part.find('[');
  if (open == std::string::npos) return std::make_pair(part, -1);
  if (part.back() != ']') return std::nullopt;
  const std::string inner = part.substr(open + 1, part.size() - open - 2);
  if (inner == "*") return std::make_pair(part.substr(0, open), -2);
  if (inner.empty() ||
      !std::all_of(inner.begin(), inner.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  return std::make_pair(part.substr(0, open), std::stoi(inner));
}

std::vector<std::string> splitDots(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (const char c : path) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

/// The robot-file node at `path` ("segments[0].damping.eta"), or an undefined node.
YAML::Node robotNode(const YAML::Node& root, const std::string& path) {
  YAML::Node node;
  node.reset(root);
  for (const auto& part : splitDots(path)) {
    // One part may carry several indices: offset[0], or a list of lists.
    const auto open = part.find('[');
    const std::string key = part.substr(0, open);
    if (key.empty() || !node.IsMap() || !node[key].IsDefined())
      return YAML::Node(YAML::NodeType::Undefined);
    // reset(), not operator=: assigning a Node handle overwrites the node it refers to.
    node.reset(node[key]);
    std::size_t at = open;
    while (at != std::string::npos && at < part.size()) {
      const auto close = part.find(']', at);
      if (close == std::string::npos) return YAML::Node(YAML::NodeType::Undefined);
      const std::string inner = part.substr(at + 1, close - at - 1);
      if (inner.empty() ||
          !std::all_of(inner.begin(), inner.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return YAML::Node(YAML::NodeType::Undefined);
      const auto i = static_cast<std::size_t>(std::stoul(inner));
      if (!node.IsSequence() || i >= node.size()) return YAML::Node(YAML::NodeType::Undefined);
      node.reset(node[i]);
      at = close + 1 < part.size() && part[close + 1] == '[' ? close + 1 : std::string::npos;
    }
  }
  return node;
}

bool isNumericScalar(const YAML::Node& n) {
  if (!n.IsScalar()) return false;
  const auto q = parseQuantity(n.Scalar());
  return static_cast<bool>(q) && std::isfinite(q->value);
}

void collectPaths(const YAML::Node& node,
                  const std::string& prefix,
                  std::vector<std::string>& out) {
  if (node.IsMap()) {
    for (const auto& e : node) {
      const std::string key = e.first.Scalar();
      collectPaths(e.second, prefix.empty() ? key : prefix + "." + key, out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      collectPaths(node[i], fmt::format("{}[{}]", prefix, i), out);
  } else if (isNumericScalar(node)) {
    out.push_back(prefix);
  }
}

// SplitMix64 finaliser.
std::uint64_t mix(std::uint64_t z) noexcept {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Uniform in (0, 1]: 53 bits of counter `k` of stream `seed`.
double uniform(std::uint64_t seed, std::uint64_t k) noexcept {
  const std::uint64_t bits = mix(seed ^ mix(k)) >> 11;
  return (static_cast<double>(bits) + 1.0) * 0x1.0p-53;
}

double standardNormal(std::uint64_t seed, std::uint64_t& k) noexcept {
  const double u1 = uniform(seed, k++);
  const double u2 = uniform(seed, k++);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

nlohmann::json num(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return "nan";
  return x > 0 ? "inf" : "-inf";
}

Expected<double> fromNum(const nlohmann::json& j, const char* field) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto s = j.get<std::string>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  }
  return Error{fmt::format("case record: field '{}': expected a number", field)};
}

nlohmann::json metricsRecord(const StepMetrics& m) {
  return nlohmann::json::array({num(m.initial),
                                num(m.target),
                                num(m.step),
                                num(m.band),
                                num(m.overshoot_resolution),
                                num(m.duration),
                                num(m.steady_state_value),
                                num(m.steady_state_error),
                                num(m.settling_time),
                                num(m.overshoot),
                                num(m.peak_time),
                                num(m.peak_value),
                                num(m.rise_time),
                                num(m.iae),
                                m.settled,
                                m.has_overshoot,
                                m.rose,
                                m.zero_step});
}

Expected<StepMetrics> metricsFromRecord(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 18)
    return Error{"case record: metrics: expected a list of 18 entries"};
  StepMetrics m;
  double* fields[] = {&m.initial,
                      &m.target,
                      &m.step,
                      &m.band,
                      &m.overshoot_resolution,
                      &m.duration,
                      &m.steady_state_value,
                      &m.steady_state_error,
                      &m.settling_time,
                      &m.overshoot,
                      &m.peak_time,
                      &m.peak_value,
                      &m.rise_time,
                      &m.iae};
  for (std::size_t i = 0; i < 14; ++i) {
    auto v = fromNum(j[i], "metrics");
    if (!v) return v.error();
    *fields[i] = *v;
  }
  m.settled = j[14].get<bool>();
  m.has_overshoot = j[15].get<bool>();
  m.rose = j[16].get<bool>();
  m.zero_step = j[17].get<bool>();
  return m;
}

nlohmann::json vectorRecord(const VectorX& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(num(v[i]));
  return a;
}

Expected<VectorX> vectorFromRecord(const nlohmann::json& j) {
  if (!j.is_array()) return Error{"case record: expected a list of numbers"};
  VectorX v(static_cast<Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    auto x = fromNum(j[i], "vector");
    if (!x) return x.error();
    v[static_cast<Index>(i)] = *x;
  }
  return v;
}

/// Shortest round-trip text of a double ("inf" when not finite).
std::string text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{}", x);
}

std::uint64_t fnv1a(std::string_view s) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// Worst over steps of one segment's cell (the table's cells), or nullopt for a failed case.
std::optional<StepMetrics> segmentWorst(const CaseResult& r, std::size_t segment) {
  if (!r.ok() || r.segments.empty()) return std::nullopt;
  std::vector<StepMetrics> cells;
  for (const auto& step : r.segments)
    if (segment < step.size()) cells.push_back(step[segment]);
  if (cells.empty()) return std::nullopt;
  auto w = combineWorst(cells);
  return w ? *w : cells.front();
}

/// The tabulated segments (those with a metric cell that is not a zero step in every case).
std::vector<std::size_t> tabulatedSegments(const Model& model) {
  std::vector<std::size_t> s(static_cast<std::size_t>(model.num_segments));
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = i;
  return s;
}

/// The worst-segment figures of a case: |e_ss| [%], T_s [s], overshoot [%]; +inf for a failed run.
struct CaseFigures {
  double abs_error{std::numeric_limits<double>::infinity()};
  double settling_time{std::numeric_limits<double>::infinity()};
  double overshoot{std::numeric_limits<double>::infinity()};
  bool settled{false};
  std::size_t worst_segment{0};
};

CaseFigures figures(const Model& model, const CaseResult& r) {
  CaseFigures f;
  if (!r.ok()) return f;
  f.abs_error = 0.0;
  f.settling_time = 0.0;
  f.overshoot = 0.0;
  f.settled = true;
  double worst_error = -1.0;
  for (const std::size_t s : tabulatedSegments(model)) {
    const auto m = segmentWorst(r, s);
    if (!m || m->zero_step) continue;
    const double e = std::abs(m->steady_state_error);
    if (e > worst_error) {
      worst_error = e;
      f.worst_segment = s;
    }
    f.abs_error = std::max(f.abs_error, e);
    f.settling_time = std::max(
        f.settling_time, m->settled ? m->settling_time : std::numeric_limits<double>::infinity());
    f.overshoot = std::max(f.overshoot, m->overshoot);
    f.settled = f.settled && m->settled;
  }
  return f;
}

/// Type-7 quantile of sorted values.
double quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  if (sorted[hi] == sorted[lo]) return sorted[lo];
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

CaseStatus statusFromName(const std::string& name, bool& ok) {
  ok = true;
  for (const auto s : {CaseStatus::kOk,
                       CaseStatus::kSetupError,
                       CaseStatus::kIntegratorFailure,
                       CaseStatus::kDiverged,
                       CaseStatus::kDeviceFault,
                       CaseStatus::kInterrupted,
                       CaseStatus::kNotRun})
    if (name == toString(s)) return s;
  ok = false;
  return CaseStatus::kNotRun;
}

}  // namespace

Expected<FactorTarget> resolveFactorPath(const std::string& path, const ExperimentSpec& spec) {
  FactorTarget t;
  const auto bad = [&]() -> Expected<FactorTarget> {
    return Error{fmt::format("a field path: one of {}", vocabulary(spec))};
  };
  for (const auto s : kSpecScalars)
    if (path == s) {
      t.kind = FactorTarget::Kind::kSpec;
      t.field = path;
      return t;
    }
  for (const char* prefix : {"plant.", "robot."}) {
    if (path.rfind(prefix, 0) == 0 && path.size() > std::strlen(prefix)) {
      t.kind = prefix[0] == 'p' ? FactorTarget::Kind::kPlant : FactorTarget::Kind::kRobot;
      t.field = path.substr(std::strlen(prefix));
      return t;
    }
  }
  const auto parts = splitDots(path);
  if (parts.size() == 2 && parts[0].rfind("controllers[", 0) == 0) {
    const auto head = splitIndex(parts[0]);
    const auto tail = splitIndex(parts[1]);
    if (!head || !tail || head->second == -1 || tail->second == -2) return bad();
    if (head->second >= 0 && static_cast<std::size_t>(head->second) >= spec.controllers.size())
      return bad();
    const std::string& f = tail->first;
    if (f != "kp" && f != "kd" && f != "ki" && f != "deadband" && f != "p") return bad();
    if (f == "p" && tail->second >= 0) return bad();
    t.kind = FactorTarget::Kind::kController;
    t.field = f;
    t.controller = head->second >= 0 ? head->second : -1;
    t.element = tail->second;
    return t;
  }
  if (parts.size() == 2 && parts[0].rfind("reference[", 0) == 0) {
    const auto head = splitIndex(parts[0]);
    const auto tail = splitIndex(parts[1]);
    if (!head || !tail || head->second < 0 || tail->first != "target" || tail->second < 0)
      return bad();
    if (static_cast<std::size_t>(head->second) >= spec.reference.size()) return bad();
    const auto& target = spec.reference[static_cast<std::size_t>(head->second)].target;
    if (tail->second >= target.size()) return bad();
    t.kind = FactorTarget::Kind::kReference;
    t.field = "target";
    t.setpoint = head->second;
    t.element = tail->second;
    return t;
  }
  return bad();
}

Expected<std::string> robotYamlText(const std::string& robot) {
  if (const auto builtin = builtinRobotYaml(robot)) return std::string(*builtin);
  return readFileBounded(robot, kMaxYamlFileBytes, "robot file");
}

std::vector<std::string> robotFieldPaths(const std::string& robot_yaml) {
  std::vector<std::string> out;
  try {
    collectPaths(YAML::Load(robot_yaml), "", out);
  } catch (const YAML::Exception&) {
    out.clear();
  }
  return out;
}

Status checkCampaignPaths(const ExperimentSpec& spec) {
  std::string errors;
  std::optional<std::string> robot_text;
  std::vector<std::string> fields;
  for (std::size_t i = 0; i < spec.campaign.factors.size(); ++i) {
    const FactorSpec& f = spec.campaign.factors[i];
    auto t = resolveFactorPath(f.path, spec);
    if (!t) {
      errors += fmt::format("{}{}: field '{}': value '{}': expected {}",
                            errors.empty() ? "" : "\n",
                            f.where.empty() ? spec.source : f.where,
                            f.field.empty() ? std::string("campaign") : f.field,
                            f.path,
                            t.error().message);
      continue;
    }
    if (t->kind != FactorTarget::Kind::kPlant && t->kind != FactorTarget::Kind::kRobot) continue;
    if (!robot_text) {
      auto text = robotYamlText(spec.robot);
      if (!text) return Error{spec.source + ": robot: " + text.error().message};
      robot_text = *text;
      fields = robotFieldPaths(*robot_text);
    }
    if (std::find(fields.begin(), fields.end(), t->field) != fields.end()) continue;
    const std::string prefix = t->kind == FactorTarget::Kind::kPlant ? "plant." : "robot.";
    std::string list;
    for (const auto& field : fields) list += (list.empty() ? "" : ", ") + prefix + field;
    errors += fmt::format(
        "{}{}: field '{}': value '{}': no such numeric field of robot {}: expected one of {}",
        errors.empty() ? "" : "\n",
        f.where.empty() ? spec.source : f.where,
        f.field.empty() ? std::string("campaign") : f.field,
        f.path,
        spec.robot,
        list);
  }
  if (!errors.empty()) return Error{errors};
  return {};
}

std::uint64_t drawSeed(std::uint64_t campaign_seed, std::size_t scenario) noexcept {
  return caseSeed(campaign_seed ^ 0xD1B54A32D192ED03ull, scenario);
}

double drawFactor(const FactorSpec& f, std::uint64_t seed) {
  std::uint64_t k = 0;
  switch (f.dist) {
    case Distribution::kUniform:
      return f.low + (f.high - f.low) * (1.0 - uniform(seed, k));  // [low, high)
    case Distribution::kNormal:
      return f.mean + f.std * standardNormal(seed, k);
    case Distribution::kLogNormal:
      return f.median * std::exp(f.sigma * standardNormal(seed, k));
    case Distribution::kTruncatedNormal:
      // The parser requires >= 0.1 % of the mass in [low, high]: 10⁵ tries fail with p < e^-100.
      for (int attempt = 0; attempt < 100000; ++attempt) {
        const double x = f.mean + f.std * standardNormal(seed, k);
        if (x >= f.low && x <= f.high) return x;
      }
      return std::clamp(f.mean, f.low, f.high);
  }
  return 0.0;
}

Expected<ExperimentSpec> caseExperimentSpec(const ExperimentSpec& spec, const CaseSpec& c) {
  ExperimentSpec s = spec;
  const auto& factors = spec.campaign.factors;
  for (std::size_t i = 0; i < factors.size() && i < c.factor_values.size(); ++i) {
    auto t = resolveFactorPath(factors[i].path, spec);
    if (!t) return t.error();
    if (t->kind != FactorTarget::Kind::kSpec) continue;
    const double v = c.factor_values[i];
    const std::string& f = t->field;
    double* target = f == "duration"                       ? &s.duration
                     : f == "control_rate"                 ? &s.control_rate
                     : f == "rtol"                         ? &s.rtol
                     : f == "divergence_angle"             ? &s.divergence_angle
                     : f == "noise.angle_std"              ? &s.noise.angle_std
                     : f == "noise.length_std"             ? &s.noise.length_std
                     : f == "noise.angle_rate_std"         ? &s.noise.angle_rate_std
                     : f == "noise.length_rate_std"        ? &s.noise.length_rate_std
                     : f == "mismatch.stiffness_scale"     ? &s.mismatch.stiffness_scale
                     : f == "mismatch.damping_scale"       ? &s.mismatch.damping_scale
                     : f == "mismatch.mass_scale"          ? &s.mismatch.mass_scale
                     : f == "mismatch.tendon_offset_scale" ? &s.mismatch.tendon_offset_scale
                                                           : nullptr;
    if (target == nullptr) continue;
    const bool positive = f != "divergence_angle" && f.rfind("noise.", 0) != 0;
    if (!std::isfinite(v) || (positive ? !(v > 0.0) : v < 0.0))
      return Error{fmt::format("campaign factor '{}': value {}: expected a finite number {}",
                               factors[i].path,
                               v,
                               positive ? "> 0" : ">= 0")};
    *target = v;
  }
  double last = 0.0;
  for (const auto& sp : c.reference) last = std::max(last, sp.time);
  if (!(s.duration > last) || s.duration > kMaxDuration)
    return Error{fmt::format("campaign: duration {} s: expected a duration in ({}, {:g}] s",
                             s.duration,
                             last,
                             kMaxDuration)};
  if (s.control_rate < 1.0 || s.control_rate > 10000.0)
    return Error{fmt::format("campaign: control_rate {} Hz: expected a rate in [1, 10000] Hz",
                             s.control_rate)};
  return s;
}

Expected<CaseModels> caseModels(const Model& model, const ExperimentSpec& spec, const CaseSpec& c) {
  const auto& factors = spec.campaign.factors;
  std::vector<std::pair<FactorTarget, double>> robot, plant;
  for (std::size_t i = 0; i < factors.size() && i < c.factor_values.size(); ++i) {
    auto t = resolveFactorPath(factors[i].path, spec);
    if (!t) return t.error();
    if (t->kind == FactorTarget::Kind::kRobot) robot.emplace_back(*t, c.factor_values[i]);
    if (t->kind == FactorTarget::Kind::kPlant) plant.emplace_back(*t, c.factor_values[i]);
  }
  if (robot.empty() && plant.empty()) return CaseModels{model, model};
  auto robot_text = robotYamlText(spec.robot);
  if (!robot_text) return robot_text.error();
  const auto build = [&](const std::vector<std::pair<FactorTarget, double>>& patches,
                         const std::vector<std::pair<FactorTarget, double>>& more,
                         const char* what) -> Expected<Model> {
    YAML::Node root;
    try {
      root = YAML::Load(*robot_text);
    } catch (const YAML::Exception& e) {
      return Error{fmt::format("robot {}: {}", spec.robot, e.what())};
    }
    for (const auto* list : {&patches, &more}) {
      for (const auto& [t, v] : *list) {
        YAML::Node node = robotNode(root, t.field);
        if (!node.IsDefined() || !isNumericScalar(node))
          return Error{fmt::format(
              "campaign factor '{}': no such numeric field of robot {}", t.field, spec.robot)};
        const auto q = parseQuantity(node.Scalar());
        const std::string unit = siUnit(q->dimension);
        node = unit.empty() ? text(v) : fmt::format("{} {}", text(v), unit);
      }
    }
    YAML::Emitter out;
    out << root;
    const std::string source =
        fmt::format("{} ({} of campaign case {})", spec.robot, what, c.index);
    auto description = parseRobotYaml(out.c_str(), source);
    if (!description) return description.error();
    description->source = model.source;
    return buildModel(*description);
  };
  const std::vector<std::pair<FactorTarget, double>> none;
  CaseModels m{model, model};
  if (!robot.empty()) {
    auto nominal = build(robot, none, "model");
    if (!nominal) return nominal.error();
    m.nominal = std::move(*nominal);
  }
  if (!plant.empty()) {
    auto p = build(robot, plant, "plant");
    if (!p) return p.error();
    m.plant = std::move(*p);
  } else {
    m.plant = m.nominal;
  }
  return m;
}

nlohmann::json caseRecord(const CaseResult& r) {
  nlohmann::json j;
  j["index"] = r.spec.index;
  j["status"] = toString(r.status);
  j["message"] = r.message;
  j["ticks"] = r.loop.ticks;
  j["unusable_ticks"] = r.loop.unusable_ticks;
  j["saturation"] = r.saturation
                        ? nlohmann::json::array(
                              {r.saturation->current, r.saturation->tension, r.saturation->speed})
                        : nlohmann::json(nullptr);
  nlohmann::json setpoints = nlohmann::json::array();
  for (const auto& sp : r.setpoints) setpoints.push_back({num(sp.time), vectorRecord(sp.target)});
  j["setpoints"] = setpoints;
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : r.steps) {
    nlohmann::json coords = nlohmann::json::array();
    for (const auto& m : s.coordinates) coords.push_back(metricsRecord(m));
    steps.push_back({{"index", s.index},
                     {"t_start", num(s.t_start)},
                     {"t_end", num(s.t_end)},
                     {"target", vectorRecord(s.target)},
                     {"coordinates", coords}});
  }
  j["steps"] = steps;
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& step : r.segments) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& m : step) cells.push_back(metricsRecord(m));
    segments.push_back(cells);
  }
  j["segments"] = segments;
  return j;
}

Expected<CaseResult> caseFromRecord(const nlohmann::json& j, const CaseSpec& c) {
  try {
    CaseResult r;
    r.spec = c;
    if (j.at("index").get<std::size_t>() != c.index)
      return Error{fmt::format(
          "case record {}: expected case {}", j.at("index").get<std::size_t>(), c.index)};
    bool ok = false;
    r.status = statusFromName(j.at("status").get<std::string>(), ok);
    if (!ok)
      return Error{"case record: unknown status '" + j.at("status").get<std::string>() + "'"};
    r.message = j.at("message").get<std::string>();
    r.loop.ticks = j.at("ticks").get<std::int64_t>();
    r.loop.unusable_ticks = j.at("unusable_ticks").get<long>();
    if (const auto& s = j.at("saturation"); s.is_array())
      r.saturation = sim::SaturationCounts{s[0].get<long>(), s[1].get<long>(), s[2].get<long>()};
    for (const auto& sp : j.at("setpoints")) {
      auto t = fromNum(sp[0], "setpoints");
      auto v = vectorFromRecord(sp[1]);
      if (!t || !v) return Error{"case record: bad set-point"};
      r.setpoints.push_back({*t, *v});
    }
    for (const auto& s : j.at("steps")) {
      SequenceStepMetrics step;
      step.index = s.at("index").get<std::size_t>();
      auto a = fromNum(s.at("t_start"), "t_start");
      auto b = fromNum(s.at("t_end"), "t_end");
      auto target = vectorFromRecord(s.at("target"));
      if (!a || !b || !target) return Error{"case record: bad step"};
      step.t_start = *a;
      step.t_end = *b;
      step.target = *target;
      for (const auto& m : s.at("coordinates")) {
        auto metrics = metricsFromRecord(m);
        if (!metrics) return metrics.error();
        step.coordinates.push_back(*metrics);
      }
      r.steps.push_back(std::move(step));
    }
    for (const auto& step : j.at("segments")) {
      std::vector<StepMetrics> cells;
      for (const auto& m : step) {
        auto metrics = metricsFromRecord(m);
        if (!metrics) return metrics.error();
        cells.push_back(*metrics);
      }
      r.segments.push_back(std::move(cells));
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    return Error{fmt::format("case record {}: {}", c.index, e.what())};
  }
}

std::string campaignFingerprint(const ExperimentSpec& spec) {
  nlohmann::json j;
  j["id"] = spec.id;
  j["variant"] = spec.variant;
  j["robot"] = spec.robot;
  if (auto text = robotYamlText(spec.robot)) j["robot_text"] = *text;
  j["targets"] = spec.target_coordinates == TargetCoordinates::kPassive ? "passive" : "actuated";
  j["duration"] = num(spec.duration);
  j["control_rate"] = num(spec.control_rate);
  j["integrator"] = spec.integrator;
  j["rtol"] = num(spec.rtol);
  j["noise"] = {num(spec.noise.angle_std),
                num(spec.noise.length_std),
                num(spec.noise.angle_rate_std),
                num(spec.noise.length_rate_std)};
  j["mismatch"] = {num(spec.mismatch.stiffness_scale),
                   num(spec.mismatch.damping_scale),
                   num(spec.mismatch.mass_scale),
                   num(spec.mismatch.tendon_offset_scale)};
  const MetricSpec& m = spec.metrics;
  j["metrics"] = {num(m.band_fraction),
                  num(m.angle_floor),
                  num(m.length_floor),
                  num(m.steady_state_fraction),
                  m.settle_at_target,
                  m.peak_is_settling,
                  m.coordinates == MetricCoordinates::kAll};
  j["path"] = loop::toString(spec.control_path);
  j["backend"] = toString(spec.backend);
  j["motor"] = {spec.motor_speed_limit, spec.ideal_actuator};
  j["divergence_angle"] = num(spec.divergence_angle);
  j["sweep"] = toString(spec.sweep.kind);
  nlohmann::json factors = nlohmann::json::array();
  for (const auto& f : spec.campaign.factors) factors.push_back(f.path);
  j["factors"] = factors;
  if (spec.campaign.criteria) {
    const auto& k = *spec.campaign.criteria;
    j["criteria"] = {num(k.steady_state_error), num(k.overshoot), num(k.settling_time), k.settled};
  }
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& c : expandCases(spec)) {
    nlohmann::json reference = nlohmann::json::array();
    for (const auto& sp : c.reference) reference.push_back({num(sp.time), vectorRecord(sp.target)});
    nlohmann::json values = nlohmann::json::array();
    for (const double v : c.factor_values) values.push_back(num(v));
    const auto& k = c.controller;
    cases.push_back({k.label,
                     k.law,
                     vectorRecord(k.kp),
                     vectorRecord(k.kd),
                     vectorRecord(k.ki),
                     k.p,
                     vectorRecord(k.deadband),
                     k.reset_integral,
                     k.gravity_compensation,
                     reference,
                     values,
                     c.seed});
  }
  j["cases"] = cases;
  return fmt::format("{:016x}", fnv1a(j.dump()));
}

bool casePasses(const ExperimentSpec& spec, const CaseResult& r) {
  if (!r.ok() || r.segments.empty()) return false;
  const CriteriaSpec k = spec.campaign.criteria.value_or(CriteriaSpec{});
  for (const auto& step : r.segments) {
    for (const auto& m : step) {
      if (m.zero_step) continue;
      if (k.settled && !m.settled) return false;
      if (m.settled && m.settling_time > k.settling_time) return false;
      if (std::abs(m.steady_state_error) > k.steady_state_error) return false;
      if (m.overshoot > k.overshoot) return false;
    }
  }
  return true;
}

std::string casesCsv(const Model& model,
                     const ExperimentSpec& spec,
                     std::span<const CaseResult> results) {
  std::string out = "index,controller,law,scenario";
  for (const auto& f : spec.campaign.factors) out += "," + csvField(f.path);
  out += ",seed,status,pass";
  for (const auto& s : model.segments)
    out += fmt::format(",{0}.abs_steady_state_error,{0}.settling_time,{0}.overshoot,{0}.settled",
                       s.name);
  out += "\n";
  for (const auto& r : results) {
    out += fmt::format("{},{},{},{}",
                       r.spec.index,
                       csvField(r.spec.controller.label),
                       r.spec.controller.law,
                       r.spec.scenario);
    for (const double v : r.spec.factor_values) out += "," + text(v);
    out += fmt::format(
        ",{},{},{}", r.spec.seed, csvField(toString(r.status)), casePasses(spec, r) ? 1 : 0);
    for (std::size_t s = 0; s < model.segments.size(); ++s) {
      const auto m = segmentWorst(r, s);
      if (!m || m->zero_step) {
        out += ",,,,";
        continue;
      }
      out +=
          fmt::format(",{},{},{},{}",
                      text(std::abs(m->steady_state_error)),
                      text(m->settled ? m->settling_time : std::numeric_limits<double>::infinity()),
                      text(m->overshoot),
                      m->settled ? 1 : 0);
    }
    out += "\n";
  }
  return out;
}

std::string factorsCsv(const Model& model,
                       const ExperimentSpec& spec,
                       std::span<const CaseResult> results) {
  std::string out =
      "controller,factor,level_low,level_high,cases,failed_runs,pass_fraction,abs_error_mean,"
      "abs_error_p50,abs_error_p95,settling_time_p50,settling_time_p95,overshoot_max\n";
  const auto row = [&](const std::string& controller,
                       const std::string& factor,
                       double lo,
                       double hi,
                       const std::vector<const CaseResult*>& group) {
    if (group.empty()) return;
    std::size_t failed = 0, passed = 0;
    std::vector<double> err, ts;
    double os_max = 0.0, err_sum = 0.0;
    for (const auto* r : group) {
      failed += r->ok() ? 0u : 1u;
      passed += casePasses(spec, *r) ? 1u : 0u;
      const CaseFigures f = figures(model, *r);
      err.push_back(f.abs_error);
      ts.push_back(f.settling_time);
      os_max = std::max(os_max, f.overshoot);
      err_sum += f.abs_error;
    }
    std::sort(err.begin(), err.end());
    std::sort(ts.begin(), ts.end());
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                       csvField(controller),
                       csvField(factor),
                       text(lo),
                       text(hi),
                       group.size(),
                       failed,
                       text(static_cast<double>(passed) / static_cast<double>(group.size())),
                       text(err_sum / static_cast<double>(group.size())),
                       text(quantile(err, 0.5)),
                       text(quantile(err, 0.95)),
                       text(quantile(ts, 0.5)),
                       text(quantile(ts, 0.95)),
                       text(os_max));
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t ci = 0; ci < spec.controllers.size(); ++ci) {
    std::vector<const CaseResult*> mine;
    for (const auto& r : results)
      if (r.spec.controller_index == ci) mine.push_back(&r);
    if (mine.empty()) continue;
    const std::string& label = spec.controllers[ci].label;
    row(label, "*", nan, nan, mine);
    for (std::size_t fi = 0; fi < spec.campaign.factors.size(); ++fi) {
      const FactorSpec& f = spec.campaign.factors[fi];
      const auto value = [&](const CaseResult* r) {
        return fi < r->spec.factor_values.size() ? r->spec.factor_values[fi] : nan;
      };
      if (f.axis >= 0) {
        for (const double level : f.values) {
          std::vector<const CaseResult*> group;
          for (const auto* r : mine)
            if (value(r) == level) group.push_back(r);
          row(label, f.path, level, level, group);
        }
        continue;
      }
      // Quintile bins of the drawn values of this controller's cases.
      std::vector<double> values;
      for (const auto* r : mine) values.push_back(value(r));
      std::sort(values.begin(), values.end());
      for (int b = 0; b < 5; ++b) {
        const double lo = quantile(values, b / 5.0);
        const double hi = quantile(values, (b + 1) / 5.0);
        std::vector<const CaseResult*> group;
        for (const auto* r : mine) {
          const double v = value(r);
          if (v >= lo && (v < hi || (b == 4 && v <= hi))) group.push_back(r);
        }
        row(label, f.path, lo, hi, group);
      }
    }
  }
  return out;
}

nlohmann::json robustnessSummary(const Model& model,
                                 const ExperimentSpec& spec,
                                 std::span<const CaseResult> results) {
  const CriteriaSpec k = spec.campaign.criteria.value_or(CriteriaSpec{});
  nlohmann::json j;
  j["criteria"] = {
      {"steady_state_error", num(k.steady_state_error)},
      {"overshoot", num(k.overshoot)},
      {"settling_time",
       k.settling_time >= 1e300 ? nlohmann::json(nullptr) : nlohmann::json(k.settling_time)},
      {"settled", k.settled}};
  nlohmann::json controllers = nlohmann::json::array();
  for (std::size_t ci = 0; ci < spec.controllers.size(); ++ci) {
    std::size_t cases = 0, passed = 0, failed = 0;
    const CaseResult* worst = nullptr;
    CaseFigures worst_f;
    for (const auto& r : results) {
      if (r.spec.controller_index != ci) continue;
      ++cases;
      passed += casePasses(spec, r) ? 1u : 0u;
      failed += r.ok() ? 0u : 1u;
      const CaseFigures f = figures(model, r);
      // Worst: a failed run, else the largest |e_ss| (ties: the first).
      const bool worse = worst == nullptr || (!r.ok() && worst->ok()) ||
                         (r.ok() == worst->ok() && r.ok() && f.abs_error > worst_f.abs_error);
      if (worse) {
        worst = &r;
        worst_f = f;
      }
    }
    if (cases == 0) continue;
    nlohmann::json c;
    c["controller"] = spec.controllers[ci].label;
    c["cases"] = cases;
    c["passed"] = passed;
    c["pass_fraction"] = static_cast<double>(passed) / static_cast<double>(cases);
    c["failed_runs"] = failed;
    nlohmann::json w;
    w["index"] = worst->spec.index;
    w["scenario"] = worst->spec.scenario;
    w["status"] = toString(worst->status);
    w["message"] = worst->message;
    nlohmann::json values = nlohmann::json::object();
    for (std::size_t fi = 0; fi < spec.campaign.factors.size(); ++fi)
      if (fi < worst->spec.factor_values.size())
        values[spec.campaign.factors[fi].path] = num(worst->spec.factor_values[fi]);
    w["factors"] = values;
    w["abs_steady_state_error"] = num(worst_f.abs_error);
    w["settling_time"] = num(worst_f.settling_time);
    w["overshoot"] = num(worst_f.overshoot);
    w["segment"] = worst->ok() ? nlohmann::json(model.segments[worst_f.worst_segment].name)
                               : nlohmann::json(nullptr);
    c["worst"] = w;
    controllers.push_back(c);
  }
  j["controllers"] = controllers;
  return j;
}

Expected<ExperimentSpec> rebuildSpec(const CampaignSource& src) {
  auto spec = parseExperimentYaml(src.spec_text, src.source);
  if (!spec) return spec;
  if (!src.variant.empty()) {
    spec = selectVariant(*spec, src.variant);
    if (!spec) return spec;
  }
  spec->robot = src.robot;
  spec->control_path = src.control_path;
  spec->campaign.draws = src.draws;
  return spec;
}

Expected<Shard> parseShard(const std::string& s) {
  const auto slash = s.find('/');
  const auto digits = [](const std::string& t) {
    return !t.empty() && t.size() < 10 &&
           std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  const std::string a = slash == std::string::npos ? std::string() : s.substr(0, slash);
  const std::string b = slash == std::string::npos ? std::string() : s.substr(slash + 1);
  if (!digits(a) || !digits(b) || std::stoul(b) == 0 || std::stoul(a) >= std::stoul(b))
    return Error{fmt::format("shard '{}': expected i/N with 0 <= i < N (e.g. 0/4)", s)};
  return Shard{std::stoul(a), std::stoul(b)};
}

std::vector<std::size_t> shardIndices(std::size_t total, const Shard& shard) {
  std::vector<std::size_t> out;
  for (std::size_t i = shard.index; i < total; i += shard.count) out.push_back(i);
  return out;
}

nlohmann::json campaignMeta(const ExperimentSpec& spec,
                            const CampaignSource& src,
                            const Shard& shard,
                            std::size_t cases_total) {
  nlohmann::json j;
  j["fingerprint"] = campaignFingerprint(spec);
  j["experiment"] = spec.id;
  j["cases_total"] = cases_total;
  j["shard"] = {{"index", shard.index}, {"count", shard.count}};
  j["source"] = src.source;
  j["variant"] = src.variant;
  j["robot"] = src.robot;
  j["control_path"] = loop::toString(src.control_path);
  j["draws"] = src.draws;
  j["spec_text"] = src.spec_text;
  return j;
}

std::vector<std::pair<std::string, std::string>> campaignFiles(const Model& model,
                                                               const ExperimentSpec& spec,
                                                               std::span<const CaseResult> results,
                                                               const nlohmann::json& meta) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("campaign.json", meta.dump(1) + "\n");
  std::string records;
  for (const auto& r : results)
    if (r.status != CaseStatus::kNotRun && r.status != CaseStatus::kInterrupted)
      records += caseRecord(r).dump() + "\n";
  files.emplace_back("cases.jsonl", records);
  if (!spec.campaign.empty()) {
    files.emplace_back("cases.csv", casesCsv(model, spec, results));
    files.emplace_back("factors.csv", factorsCsv(model, spec, results));
    files.emplace_back("robustness.json", robustnessSummary(model, spec, results).dump(1) + "\n");
  }
  return files;
}

std::string CaseJournal::pathFor(const std::string& dir) {
  const std::filesystem::path d = std::filesystem::path(dir).lexically_normal();
  return (d.parent_path() / ("." + d.filename().string() + ".journal.jsonl")).string();
}

Expected<CaseJournal> CaseJournal::open(const std::string& path,
                                        const std::string& fingerprint,
                                        bool resume) {
  CaseJournal j;
  j.path_ = path;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  if (resume && std::filesystem::exists(path, ec)) {
    auto text = readFileBounded(path, std::size_t{1} << 34, "campaign journal");
    if (!text) return text.error();
    std::istringstream lines(*text);
    std::string line;
    bool header = true;
    while (std::getline(lines, line)) {
      // A line cut short by a kill is skipped (the case runs again).
      const auto rec = nlohmann::json::parse(line, nullptr, false);
      if (rec.is_discarded() || !rec.is_object()) continue;
      if (header) {
        header = false;
        const std::string theirs = rec.value("fingerprint", std::string());
        if (theirs != fingerprint)
          return Error{fmt::format(
              "{}: journal of another campaign (fingerprint {}, this campaign {}): remove it or "
              "run without --resume",
              path,
              theirs,
              fingerprint)};
        continue;
      }
      const std::string status = rec.value("status", std::string());
      if (status == toString(CaseStatus::kNotRun) || status == toString(CaseStatus::kInterrupted))
        continue;
      j.loaded_.emplace_back(rec.value("index", std::size_t{0}), rec);
    }
    j.fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (j.fd_ < 0)
      return Error{fmt::format("{}: cannot open the journal: {}", path, std::strerror(errno))};
    if (header) {  // empty journal: write the header
      if (auto s = j.append({{"fingerprint", fingerprint}}); !s) return Error{s.message()};
    }
    return j;
  }
  j.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (j.fd_ < 0)
    return Error{fmt::format("{}: cannot create the journal: {}", path, std::strerror(errno))};
  if (auto s = j.append({{"fingerprint", fingerprint}}); !s) return Error{s.message()};
  return j;
}

CaseJournal::CaseJournal(CaseJournal&& o) noexcept
    : fd_(o.fd_), path_(std::move(o.path_)), loaded_(std::move(o.loaded_)) {
  o.fd_ = -1;
}

CaseJournal& CaseJournal::operator=(CaseJournal&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    path_ = std::move(o.path_);
    loaded_ = std::move(o.loaded_);
    o.fd_ = -1;
  }
  return *this;
}

CaseJournal::~CaseJournal() {
  if (fd_ >= 0) ::close(fd_);
}

Status CaseJournal::append(const nlohmann::json& record) {
  const std::string line = record.dump() + "\n";
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error{fmt::format("{}: cannot write: {}", path_, std::strerror(errno))};
    done += static_cast<std::size_t>(n);
  }
  return {};
}

void CaseJournal::remove() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

Expected<CampaignFolder> readCampaignFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  CampaignFolder f;
  f.dir = dir;
  const std::string meta_path = (fs::path(dir) / "campaign.json").string();
  auto meta = readFileBounded(meta_path, std::size_t{1} << 26, "campaign.json");
  if (!meta) return Error{fmt::format("{}: not a campaign folder ({})", dir, meta.error().message)};
  f.meta = nlohmann::json::parse(*meta, nullptr, false);
  if (f.meta.is_discarded() || !f.meta.contains("fingerprint"))
    return Error{meta_path + ": not valid campaign metadata"};
  const std::string rec_path = (fs::path(dir) / "cases.jsonl").string();
  auto records = readFileBounded(rec_path, std::size_t{1} << 34, "cases.jsonl");
  if (!records) return records.error();
  std::istringstream lines(*records);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    auto rec = nlohmann::json::parse(line, nullptr, false);
    if (rec.is_discarded()) return Error{fmt::format("{}:{}: not a JSON record", rec_path, n)};
    f.records.push_back(std::move(rec));
  }
  return f;
}

Expected<MergedCampaign> mergeCampaignFolders(std::span<const std::string> dirs) {
  if (dirs.empty()) return Error{"no folders given"};
  std::vector<CampaignFolder> folders;
  for (const auto& d : dirs) {
    auto f = readCampaignFolder(d);
    if (!f) return f.error();
    folders.push_back(std::move(*f));
  }
  const std::string fp = folders.front().meta["fingerprint"].get<std::string>();
  for (const auto& f : folders) {
    const std::string theirs = f.meta["fingerprint"].get<std::string>();
    if (theirs != fp)
      return Error{
          fmt::format("{} (campaign {}) and {} (campaign {}) are shards of different campaigns: "
                      "expected folders of one campaign",
                      folders.front().dir,
                      fp,
                      f.dir,
                      theirs)};
  }
  MergedCampaign m;
  m.fingerprint = fp;
  const auto& meta = folders.front().meta;
  m.source.spec_text = meta.value("spec_text", std::string());
  m.source.source = meta.value("source", std::string());
  m.source.variant = meta.value("variant", std::string());
  m.source.robot = meta.value("robot", std::string());
  m.source.control_path = meta.value("control_path", std::string()) == "stack"
                              ? ControlPath::kStack
                              : ControlPath::kTorque;
  m.source.draws = meta.value("draws", std::size_t{0});
  auto spec = rebuildSpec(m.source);
  if (!spec) return Error{"the campaign's spec: " + spec.error().message};
  m.spec = std::move(*spec);
  if (const std::string again = campaignFingerprint(m.spec); again != fp)
    return Error{fmt::format(
        "{}: the spec rebuilt from campaign.json has fingerprint {}, expected {} (another "
        "softshape version or a changed robot file)",
        folders.front().dir,
        again,
        fp)};
  const std::vector<CaseSpec> cases = expandCases(m.spec);
  std::vector<const nlohmann::json*> by_index(cases.size(), nullptr);
  std::vector<std::string> from(cases.size());
  for (const auto& f : folders) {
    for (const auto& rec : f.records) {
      const auto i = rec.value("index", cases.size());
      if (i >= cases.size())
        return Error{fmt::format("{}: case {}: expected an index < {}", f.dir, i, cases.size())};
      if (by_index[i] != nullptr && *by_index[i] != rec)
        return Error{fmt::format(
            "case {} differs between {} and {}: expected one result per case", i, from[i], f.dir)};
      by_index[i] = &rec;
      from[i] = f.dir;
    }
  }
  std::vector<std::size_t> missing;
  for (std::size_t i = 0; i < cases.size(); ++i)
    if (by_index[i] == nullptr) missing.push_back(i);
  if (!missing.empty()) {
    std::string list;
    for (std::size_t k = 0; k < missing.size() && k < 10; ++k)
      list += (k ? ", " : "") + std::to_string(missing[k]);
    if (missing.size() > 10) list += ", ...";
    return Error{fmt::format("{} of {} cases missing ({}): expected every shard's folder",
                             missing.size(),
                             cases.size(),
                             list)};
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    auto r = caseFromRecord(*by_index[i], cases[i]);
    if (!r) return Error{from[i] + ": " + r.error().message};
    m.results.push_back(std::move(*r));
  }
  return m;
}

}  // namespace softshape::experiment
