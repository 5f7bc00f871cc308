// Experiment spec writer (YAML::Emitter), the inverse of parseExperimentYaml for the keys it
// writes (spec_writer.hpp).
#include "softshape/experiment/spec_writer.hpp"

#include <cmath>
#include <fmt/format.h>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace softshape::experiment {
namespace {

/// Collects the fields the writer cannot express (non-finite numbers), reported at once.
struct Problems {
  std::vector<std::string> list;
  void add(std::string what) { list.push_back(std::move(what)); }
};

/// The shortest text that reads back as the same double ("0.2", "15", "1e-05").
std::string number(double x, const std::string& field, Problems& problems) {
  if (!std::isfinite(x)) problems.add(fmt::format("field '{}': value {}: not finite", field, x));
  return fmt::format("{}", x);
}

void emitNumber(YAML::Emitter& out, double x, const std::string& field, Problems& problems) {
  out << number(x, field, problems);
}

/// A scalar when the vector has one entry (broadcast), a flow list otherwise.
void emitGain(YAML::Emitter& out, const VectorX& v, const std::string& field, Problems& problems) {
  if (v.size() == 1) {
    emitNumber(out, v[0], field, problems);
    return;
  }
  out << YAML::Flow << YAML::BeginSeq;
  for (Index i = 0; i < v.size(); ++i)
    emitNumber(out, v[i], fmt::format("{}[{}]", field, i), problems);
  out << YAML::EndSeq;
}

void emitList(YAML::Emitter& out, const VectorX& v, const std::string& field, Problems& problems) {
  out << YAML::Flow << YAML::BeginSeq;
  for (Index i = 0; i < v.size(); ++i)
    emitNumber(out, v[i], fmt::format("{}[{}]", field, i), problems);
  out << YAML::EndSeq;
}

bool hasIntegral(std::string_view law) {
  return law == "pid" || law == "pidplus" || law.rfind("psatid", 0) == 0;
}

bool defaultMetrics(const MetricSpec& m) {
  const MetricSpec d;
  return m.band_fraction == d.band_fraction && m.angle_floor == d.angle_floor &&
         m.length_floor == d.length_floor && m.steady_state_fraction == d.steady_state_fraction &&
         m.settle_at_target == d.settle_at_target && m.peak_is_settling == d.peak_is_settling &&
         m.coordinates == d.coordinates;
}

}  // namespace

Expected<std::string> experimentYaml(const ExperimentSpec& spec,
                                     const std::string& header_comment) {
  Problems problems;
  if (!spec.campaign.empty())
    problems.add("field 'campaign': the writer writes specs without a campaign only");
  if (spec.sweep.kind != SweepKind::kNone)
    problems.add(fmt::format("field 'sweep': kind {}: the writer writes sweep kind none only",
                             toString(spec.sweep.kind)));
  if (!defaultMetrics(spec.metrics))
    problems.add("field 'metrics': the writer writes the default metric options only");
  if (spec.backend != ExperimentBackend::kSim)
    problems.add(fmt::format("backend {}: not a spec key (softshape experiment --backend)",
                             toString(spec.backend)));
  if (spec.reference.empty()) problems.add("field 'reference': empty: expected a set-point");
  if (spec.controllers.empty()) problems.add("field 'controllers': empty: expected a controller");

  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "id" << YAML::Value << YAML::DoubleQuoted << spec.id;
  if (!spec.title.empty())
    out << YAML::Key << "title" << YAML::Value << YAML::DoubleQuoted << spec.title;
  out << YAML::Key << "robot" << YAML::Value << YAML::DoubleQuoted << spec.robot;
  out << YAML::Key << "targets" << YAML::Value
      << (spec.target_coordinates == TargetCoordinates::kPassive ? "passive" : "actuated");
  out << YAML::Key << "reference" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < spec.reference.size(); ++i) {
    const SetpointSpec& sp = spec.reference[i];
    const std::string field = fmt::format("reference[{}]", i);
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "time" << YAML::Value;
    emitNumber(out, sp.time, field + ".time", problems);
    out << YAML::Key << "target" << YAML::Value;
    emitList(out, sp.target, field + ".target", problems);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "duration" << YAML::Value;
  emitNumber(out, spec.duration, "duration", problems);
  out << YAML::Key << "control_rate" << YAML::Value;
  emitNumber(out, spec.control_rate, "control_rate", problems);
  out << YAML::Key << "integrator" << YAML::Value << spec.integrator;
  out << YAML::Key << "rtol" << YAML::Value;
  emitNumber(out, spec.rtol, "rtol", problems);
  out << YAML::Key << "control_path" << YAML::Value
      << (spec.control_path == ControlPath::kStack ? "stack" : "torque");
  out << YAML::Key << "motor_speed_limit" << YAML::Value << spec.motor_speed_limit;
  out << YAML::Key << "ideal_actuator" << YAML::Value << spec.ideal_actuator;
  out << YAML::Key << "seed" << YAML::Value << fmt::format("{}", spec.seed);
  out << YAML::Key << "divergence_angle" << YAML::Value;
  emitNumber(out, spec.divergence_angle, "divergence_angle", problems);
  if (!spec.snapshot_times.empty()) {
    out << YAML::Key << "snapshot_times" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (std::size_t i = 0; i < spec.snapshot_times.size(); ++i)
      emitNumber(out, spec.snapshot_times[i], fmt::format("snapshot_times[{}]", i), problems);
    out << YAML::EndSeq;
  }
  const NoiseSpec& n = spec.noise;
  if (n.angle_std != 0.0 || n.length_std != 0.0 || n.angle_rate_std != 0.0 ||
      n.length_rate_std != 0.0) {
    out << YAML::Key << "noise" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "angle_std" << YAML::Value;
    emitNumber(out, n.angle_std, "noise.angle_std", problems);
    out << YAML::Key << "length_std" << YAML::Value;
    emitNumber(out, n.length_std, "noise.length_std", problems);
    out << YAML::Key << "angle_rate_std" << YAML::Value;
    emitNumber(out, n.angle_rate_std, "noise.angle_rate_std", problems);
    out << YAML::Key << "length_rate_std" << YAML::Value;
    emitNumber(out, n.length_rate_std, "noise.length_rate_std", problems);
    out << YAML::EndMap;
  }
  const MismatchSpec& mm = spec.mismatch;
  if (mm.stiffness_scale != 1.0 || mm.damping_scale != 1.0 || mm.mass_scale != 1.0 ||
      mm.tendon_offset_scale != 1.0) {
    out << YAML::Key << "mismatch" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "stiffness_scale" << YAML::Value;
    emitNumber(out, mm.stiffness_scale, "mismatch.stiffness_scale", problems);
    out << YAML::Key << "damping_scale" << YAML::Value;
    emitNumber(out, mm.damping_scale, "mismatch.damping_scale", problems);
    out << YAML::Key << "mass_scale" << YAML::Value;
    emitNumber(out, mm.mass_scale, "mismatch.mass_scale", problems);
    if (mm.tendon_offset_scale != 1.0) {
      out << YAML::Key << "tendon_offset_scale" << YAML::Value;
      emitNumber(out, mm.tendon_offset_scale, "mismatch.tendon_offset_scale", problems);
    }
    out << YAML::EndMap;
  }
  out << YAML::Key << "controllers" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < spec.controllers.size(); ++i) {
    const ControllerSpec& c = spec.controllers[i];
    const std::string field = fmt::format("controllers[{}]", i);
    out << YAML::Flow << YAML::BeginMap;
    if (!c.label.empty())
      out << YAML::Key << "label" << YAML::Value << YAML::DoubleQuoted << c.label;
    out << YAML::Key << "law" << YAML::Value << c.law;
    out << YAML::Key << "kp" << YAML::Value;
    emitGain(out, c.kp, field + ".kp", problems);
    out << YAML::Key << "kd" << YAML::Value;
    emitGain(out, c.kd, field + ".kd", problems);
    if (hasIntegral(c.law)) {
      out << YAML::Key << "ki" << YAML::Value;
      emitGain(out, c.ki, field + ".ki", problems);
    }
    if (c.law == "psatid-poly") out << YAML::Key << "p" << YAML::Value << c.p;
    if (c.deadband.size() > 0 && c.deadband.cwiseAbs().maxCoeff() != 0.0) {
      out << YAML::Key << "deadband" << YAML::Value;
      emitGain(out, c.deadband, field + ".deadband", problems);  // one value or one per coordinate
    }
    if (c.reset_integral) out << YAML::Key << "reset_integral" << YAML::Value << true;
    if (!c.gravity_compensation) out << YAML::Key << "gravity_compensation" << YAML::Value << false;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  if (!out.good()) problems.add(std::string("YAML emitter: ") + out.GetLastError());
  if (!problems.list.empty()) {
    std::string message = "experiment spec writer: ";
    for (std::size_t i = 0; i < problems.list.size(); ++i)
      message += (i == 0 ? "" : "\n") + problems.list[i];
    return Error{message};
  }

  std::string text;
  std::size_t start = 0;
  while (!header_comment.empty() && start <= header_comment.size()) {
    const std::size_t end = header_comment.find('\n', start);
    const std::string_view line =
        std::string_view(header_comment)
            .substr(start, end == std::string::npos ? std::string::npos : end - start);
    text += line.empty() ? std::string("#\n") : "# " + std::string(line) + "\n";
    if (end == std::string::npos || end + 1 == header_comment.size()) break;
    start = end + 1;
  }
  text += out.c_str();
  text += '\n';
  return text;
}

}  // namespace softshape::experiment
