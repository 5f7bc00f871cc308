// Robot file reader and validator (robot_file.hpp; format reference robots/README.md).
//
// Every problem becomes one line "<source>:<line>:<col>: field '<path>': <value|missing|...>:
// expected <what>"; all problems of a file are reported together. No exception escapes.

#include "softshape/model/robot_file.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "softshape/core/read_file.hpp"
#include "softshape/model/validity.hpp"
#include "softshape/model/yaml_reader.hpp"

#include "robot_file_embedded.hpp"

namespace softshape {
namespace {

constexpr int kMinQuadraturePoints = 2;
constexpr int kMaxQuadraturePoints = 32;
constexpr int kMaxMotorId = 252;
constexpr double kQuaternionNormTolerance = 1e-3;

using yaml_reader::boolean;
using yaml_reader::Bound;
using yaml_reader::Entry;
using yaml_reader::integer;
using yaml_reader::MapView;
using yaml_reader::parseInteger;
using yaml_reader::quantity;
using yaml_reader::quantityExpectation;
using yaml_reader::quantityNode;
using yaml_reader::Reader;
using yaml_reader::text;

// ---------------------------------------------------------------------------------------------
// Scalars in plausible ranges

/// "a length in 0.0001..1 m"; "in (0, 1e+12]" when the lower end is open.
std::string rangeExpectation(Dimension dimension, const ParameterRange& range) {
  const std::string unit = siUnit(dimension);
  const std::string suffix = unit.empty() ? "" : " " + unit;
  const std::string interval = range.lo_open ? fmt::format("({:g}, {:g}]", range.lo, range.hi)
                                             : fmt::format("{:g}..{:g}", range.lo, range.hi);
  return fmt::format("{} in {}{}", dimensionNoun(dimension), interval, suffix);
}

/// What a value outside its plausible range is told.
constexpr std::string_view kPlausibleNote = " (plausible range, docs/model.md §8)";

/// A quantity that must lie in a plausible range.
std::optional<double> quantityInRange(Reader& reader,
                                      const MapView& map,
                                      std::string_view key,
                                      Dimension dimension,
                                      const ParameterRange& range) {
  return yaml_reader::quantityWhere(
      reader,
      map,
      key,
      dimension,
      rangeExpectation(dimension, range),
      [&range](double v) { return range.contains(v); },
      true,
      kPlausibleNote);
}

/// Entries of a parsed list (node) outside `range` are reported; false when one was.
bool listInRange(Reader& reader,
                 const YAML::Node& node,
                 const std::string& path,
                 std::span<const Dimension> entry_dims,
                 const std::vector<double>& values,
                 const ParameterRange& range) {
  bool ok = true;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (range.contains(values[k])) continue;
    reader.failValue(node[k],
                     fmt::format("{}[{}]", path, k),
                     rangeExpectation(entry_dims[k], range) + std::string(kPlausibleNote));
    ok = false;
  }
  return ok;
}

// ---------------------------------------------------------------------------------------------
// Vectors, rotations, transforms

/// A sequence with exactly dims.size() quantities (entry k of dimension dims[k]).
std::optional<std::vector<double>> quantityList(Reader& reader,
                                                const YAML::Node& node,
                                                const std::string& path,
                                                std::span<const Dimension> entry_dims,
                                                Bound bound,
                                                std::string_view what) {
  if (!node.IsSequence() || node.size() != entry_dims.size()) {
    reader.failValue(node, path, fmt::format("a list of {} {}", entry_dims.size(), what));
    return std::nullopt;
  }
  std::vector<double> values;
  bool ok = true;
  for (std::size_t k = 0; k < entry_dims.size(); ++k) {
    auto v = quantityNode(reader, node[k], fmt::format("{}[{}]", path, k), entry_dims[k], bound);
    ok = ok && v.has_value();
    values.push_back(v.value_or(0.0));
  }
  if (!ok) return std::nullopt;
  return values;
}

std::optional<Vector3> vector3(Reader& reader,
                               const YAML::Node& node,
                               const std::string& path,
                               Dimension dimension,
                               Bound bound) {
  const std::array<Dimension, 3> entry_dims{dimension, dimension, dimension};
  const std::string what = fmt::format("entries, each {}", quantityExpectation(dimension, bound));
  auto v = quantityList(reader, node, path, entry_dims, bound, what);
  if (!v) return std::nullopt;
  return Vector3((*v)[0], (*v)[1], (*v)[2]);
}

/// [w, x, y, z] (bare numbers, unit norm within 1e-3) or {axis: [x, y, z], angle: <angle>}.
std::optional<Quaternion> rotation(Reader& reader,
                                   const YAML::Node& node,
                                   const std::string& path) {
  constexpr std::string_view kExpectation =
      "a unit quaternion [w, x, y, z] or {axis: [x, y, z], angle: <angle>}";
  if (node.IsMap()) {
    MapView map(reader, node, path, {"axis", "angle"});
    const std::array<Dimension, 3> entry_dims{};
    std::optional<std::vector<double>> axis;
    if (const Entry* e = map.lookup("axis", true, "a list of 3 numbers")) {
      axis =
          quantityList(reader, e->value, map.childPath("axis"), entry_dims, Bound::kAny, "numbers");
    }
    const auto angle = quantity(reader, map, "angle", dims::kAngle, Bound::kAny);
    if (!axis || !angle) return std::nullopt;
    const Vector3 a((*axis)[0], (*axis)[1], (*axis)[2]);
    if (!(a.norm() > 1e-12)) {
      reader.failValue(map.find("axis")->value, map.childPath("axis"), "an axis of non-zero norm");
      return std::nullopt;
    }
    return Quaternion(Eigen::AngleAxisd(*angle, a.normalized()));
  }
  const std::array<Dimension, 4> entry_dims{};
  if (!node.IsSequence()) {
    reader.failValue(node, path, kExpectation);
    return std::nullopt;
  }
  auto v = quantityList(reader, node, path, entry_dims, Bound::kAny, "numbers [w, x, y, z]");
  if (!v) return std::nullopt;
  Quaternion q((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
  const double norm = q.norm();
  if (!(norm > 1e-12)) {
    reader.failValue(node, path, "a quaternion [w, x, y, z] of non-zero norm");
    return std::nullopt;
  }
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    reader.failValue(node,
                     path,
                     fmt::format("a unit quaternion [w, x, y, z] (norm {:.6g}, allowed 1 +- {})",
                                 norm,
                                 kQuaternionNormTolerance));
    return std::nullopt;
  }
  q.normalize();
  return q;
}

std::optional<RigidTransform> transform(Reader& reader,
                                        const YAML::Node& node,
                                        const std::string& path) {
  MapView map(reader, node, path, {"translation", "rotation"});
  if (!map.valid()) return std::nullopt;
  RigidTransform t;
  bool ok = true;
  if (const Entry* e = map.lookup("translation", false, "a list of 3 lengths")) {
    auto v = vector3(reader, e->value, map.childPath("translation"), dims::kLength, Bound::kAny);
    // Every offset of the robot (base, mounts) within plausible::kMaxBodyOffset of its frame.
    static constexpr ParameterRange kOffset{-plausible::kMaxBodyOffset, plausible::kMaxBodyOffset};
    static constexpr std::array<Dimension, 3> kDims{dims::kLength, dims::kLength, dims::kLength};
    if (v && !listInRange(reader,
                          e->value,
                          map.childPath("translation"),
                          kDims,
                          {(*v)[0], (*v)[1], (*v)[2]},
                          kOffset))
      v.reset();
    ok = ok && v.has_value();
    if (v) t.translation = *v;
  }
  if (const Entry* e = map.lookup("rotation", false, "a rotation")) {
    auto q = rotation(reader, e->value, map.childPath("rotation"));
    ok = ok && q.has_value();
    if (q) t.rotation = *q;
  }
  if (!ok) return std::nullopt;
  return t;
}

/// Items of an optional (or required) list.
std::optional<YAML::Node> list(Reader& reader,
                               const MapView& map,
                               std::string_view key,
                               bool required,
                               std::string_view what) {
  const std::string expectation = fmt::format("a list of {}", what);
  const Entry* e = map.lookup(key, required, expectation);
  if (e == nullptr) return std::nullopt;
  if (!e->value.IsSequence() || (required && e->value.size() == 0)) {
    reader.failValue(e->value,
                     map.childPath(key),
                     required ? fmt::format("a non-empty list of {}", what) : expectation);
    return std::nullopt;
  }
  return e->value;
}

/// A reference to item `kind` by index (0-based) or by name.
std::optional<int> reference(Reader& reader,
                             const MapView& map,
                             std::string_view key,
                             std::string_view kind,
                             const std::vector<std::string>& names) {
  const std::string expectation =
      names.empty() ? fmt::format("a {} index (the file defines no {}s)", kind, kind)
                    : fmt::format("a {} index in 0..{} or a {} name", kind, names.size() - 1, kind);
  const Entry* e = map.lookup(key, true, expectation);
  if (e == nullptr) return std::nullopt;
  if (e->value.IsScalar()) {
    const std::string& s = e->value.Scalar();
    if (const auto index = parseInteger(s)) {
      if (*index >= 0 && *index < static_cast<long long>(names.size())) {
        return static_cast<int>(*index);
      }
    } else {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == s) return static_cast<int>(i);
      }
    }
  }
  reader.failValue(e->value, map.childPath(key), expectation);
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Sections

struct ItemMarks {
  YAML::Mark item;
  YAML::Mark name;
  YAML::Node actuated;  // segments only
  YAML::Node frozen;    // segments only
};

/// What every list item starts with: its marks, then its optional name (`default_name` when it has
/// none). False when the item is not a map.
bool itemName(Reader& reader,
              const MapView& map,
              std::string default_name,
              std::string& name,
              ItemMarks& marks) {
  marks.item = map.node().Mark();
  marks.name = map.node().Mark();
  if (!map.valid()) return false;
  name = std::move(default_name);
  if (const Entry* e = map.find("name")) marks.name = e->value.Mark();
  if (auto n = text(reader, map, "name", false)) name = *n;
  return true;
}

void parseDamping(Reader& reader, const MapView& segment, SegmentDescription& s) {
  constexpr std::string_view kExpectation =
      "a map with exactly one of eta (a time in 0..100 s, D = eta K) or diagonal (a list "
      "[N*m*s/rad, "
      "N*m*s/rad, N*s/m])";
  const Entry* e = segment.lookup("damping", true, kExpectation);
  if (e == nullptr) return;
  const std::string path = segment.childPath("damping");
  if (!e->value.IsMap()) {
    std::string expectation(kExpectation);
    if (e->value.IsScalar()) expectation += " (a unit-less or scalar damping is ambiguous)";
    reader.failValue(e->value, path, expectation);
    return;
  }
  MapView map(reader, e->value, path, {"eta", "diagonal"});
  const bool has_eta = map.find("eta") != nullptr;
  const bool has_diagonal = map.find("diagonal") != nullptr;
  if (has_eta == has_diagonal) {
    reader.failValue(e->value,
                     path,
                     std::string(kExpectation) +
                         (has_eta ? " (damping given both ways)" : " (no damping given)"));
    return;
  }
  if (has_eta) {
    s.damping_eta = quantityInRange(reader, map, "eta", dims::kTime, plausible::kDampingTime);
    return;
  }
  const std::array<Dimension, 3> entry_dims{
      dims::kRotationalDamping, dims::kRotationalDamping, dims::kLinearDamping};
  if (const Entry* d = map.lookup("diagonal", true, "a list of 3 dampings")) {
    auto v = quantityList(reader,
                          d->value,
                          map.childPath("diagonal"),
                          entry_dims,
                          Bound::kNonNegative,
                          "dampings [N*m*s/rad, N*m*s/rad, N*s/m], each >= 0");
    if (v && listInRange(reader,
                         d->value,
                         map.childPath("diagonal"),
                         entry_dims,
                         *v,
                         plausible::kDampingEntry)) {
      s.damping_diagonal = Vector3((*v)[0], (*v)[1], (*v)[2]);
    }
  }
}

void parseFrozen(Reader& reader, const Entry& e, const std::string& path, SegmentDescription& s) {
  constexpr std::array<std::string_view, 3> kCoordinates{"dx", "dy", "dL"};
  constexpr std::string_view kExpectation =
      "a list of distinct coordinates from dx, dy, dL (Δx, Δy, δL), at most two";
  if (!e.value.IsSequence()) {
    reader.failValue(e.value, path, kExpectation);
    return;
  }
  std::array<bool, 3> frozen{false, false, false};
  for (std::size_t k = 0; k < e.value.size(); ++k) {
    const YAML::Node item = e.value[k];
    const auto it = item.IsScalar()
                        ? std::find(kCoordinates.begin(), kCoordinates.end(), item.Scalar())
                        : kCoordinates.end();
    if (it == kCoordinates.end()) {
      reader.failValue(item, fmt::format("{}[{}]", path, k), kExpectation);
      return;
    }
    const auto index = static_cast<std::size_t>(it - kCoordinates.begin());
    if (frozen[index]) {
      reader.failValue(item, fmt::format("{}[{}]", path, k), "each coordinate at most once");
      return;
    }
    frozen[index] = true;
  }
  if (frozen[0] && frozen[1] && frozen[2]) {
    reader.failValue(e.value,
                     path,
                     "at most two frozen coordinates (a segment with no free coordinate is rigid: "
                     "describe it as a rigid body instead)");
    return;
  }
  s.frozen = frozen;
}

void parseSegment(Reader& reader,
                  const YAML::Node& node,
                  const std::string& path,
                  std::size_t index,
                  SegmentDescription& s,
                  ItemMarks& marks) {
  MapView map(reader,
              node,
              path,
              {"name",
               "rest_length",
               "radius",
               "mass",
               "youngs_modulus",
               "poisson_ratio",
               "damping",
               "stiffness",
               "frozen",
               "actuated",
               "mount"});
  if (!itemName(reader, map, fmt::format("S{}", index + 1), s.name, marks)) return;
  const auto rest_length =
      quantityInRange(reader, map, "rest_length", dims::kLength, plausible::kRestLength);
  const auto radius = quantityInRange(reader, map, "radius", dims::kLength, plausible::kRadius);
  const auto mass = quantity(reader, map, "mass", dims::kMass, Bound::kPositive);
  if (rest_length && radius && mass) {
    // The mass of the silicone over its volume: a wrong unit or a misplaced decimal shows here.
    const double density = *mass / (std::numbers::pi * *radius * *radius * *rest_length);
    if (!plausible::kDensity.contains(density)) {
      reader.failValue(map.find("mass")->value,
                       map.childPath("mass"),
                       fmt::format("a mass giving a density mass / (pi radius^2 rest_length) in "
                                   "{:g}..{:g} kg/m^3 (got {:.4g} kg/m^3; plausible range, "
                                   "docs/model.md §8)",
                                   plausible::kDensity.lo,
                                   plausible::kDensity.hi,
                                   density));
    }
  }
  s.rest_length = rest_length.value_or(0);
  s.radius = radius.value_or(0);
  s.mass = mass.value_or(0);
  s.youngs_modulus =
      quantityInRange(reader, map, "youngs_modulus", dims::kPressure, plausible::kYoungsModulus)
          .value_or(0);
  constexpr std::string_view kPoisson = "a dimensionless number in (-1, 0.5]";
  if (const Entry* e = map.lookup("poisson_ratio", true, kPoisson)) {
    auto nu = quantityNode(
        reader, e->value, map.childPath("poisson_ratio"), dims::kDimensionless, Bound::kAny);
    if (nu && !(*nu > -1.0 && *nu <= 0.5)) {
      reader.failValue(e->value, map.childPath("poisson_ratio"), kPoisson);
    } else if (nu) {
      s.poisson_ratio = *nu;
    }
  }
  parseDamping(reader, map, s);
  if (const Entry* e = map.lookup("stiffness", false, "a list of 3 stiffnesses")) {
    const std::array<Dimension, 3> entry_dims{
        dims::kRotationalStiffness, dims::kRotationalStiffness, dims::kLinearStiffness};
    auto v = quantityList(reader,
                          e->value,
                          map.childPath("stiffness"),
                          entry_dims,
                          Bound::kPositive,
                          "stiffnesses [N*m/rad, N*m/rad, N/m], each > 0");
    if (v && listInRange(reader,
                         e->value,
                         map.childPath("stiffness"),
                         entry_dims,
                         *v,
                         plausible::kStiffnessEntry)) {
      s.stiffness_diagonal = Vector3((*v)[0], (*v)[1], (*v)[2]);
    }
  }
  if (const Entry* e = map.lookup("frozen", false, "a list of coordinates")) {
    marks.frozen = e->value;
    parseFrozen(reader, *e, map.childPath("frozen"), s);
  }
  if (const Entry* e = map.find("actuated")) marks.actuated = e->value;
  s.actuated = boolean(reader, map, "actuated").value_or(false);
  if (const Entry* e = map.lookup("mount", false, "a transform")) {
    if (auto t = transform(reader, e->value, map.childPath("mount"))) s.mount = *t;
  }
}

void parseMotor(Reader& reader,
                const YAML::Node& node,
                const std::string& path,
                std::size_t index,
                MotorDescription& m,
                ItemMarks& marks) {
  MapView map(reader,
              node,
              path,
              {"name",
               "id",
               "spool_radius",
               "torque_constant",
               "current_unit",
               "current_limit",
               "speed_limit",
               "stall_torque",
               "direction"});
  if (!itemName(reader, map, fmt::format("motor{}", index), m.name, marks)) return;
  m.id = static_cast<int>(integer(reader, map, "id", 0, kMaxMotorId).value_or(-1));
  m.spool_radius =
      quantity(reader, map, "spool_radius", dims::kLength, Bound::kPositive).value_or(0);
  m.torque_constant =
      quantity(reader, map, "torque_constant", dims::kTorqueConstant, Bound::kPositive).value_or(0);
  m.current_unit =
      quantity(reader, map, "current_unit", dims::kCurrent, Bound::kPositive).value_or(0);
  m.current_limit = static_cast<int>(integer(reader, map, "current_limit", 1, 32767).value_or(0));
  m.speed_limit =
      quantity(reader, map, "speed_limit", dims::kAngularVelocity, Bound::kPositive).value_or(0);
  m.stall_torque =
      quantity(reader, map, "stall_torque", dims::kTorque, Bound::kPositive, false).value_or(0);
  constexpr std::string_view kDirection = "+1 or -1";
  if (const Entry* e = map.lookup("direction", true, kDirection)) {
    const auto d = e->value.IsScalar() ? parseInteger(e->value.Scalar()) : std::nullopt;
    if (d && (*d == 1 || *d == -1)) {
      m.direction = static_cast<int>(*d);
    } else {
      reader.failValue(e->value, map.childPath("direction"), kDirection);
    }
  }
}

std::optional<Matrix3> inertia(Reader& reader, const YAML::Node& node, const std::string& path) {
  constexpr std::string_view kShape =
      "a list [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of moments of inertia [kg*m^2]";
  if (!node.IsSequence() || (node.size() != 3 && node.size() != 6)) {
    reader.failValue(node, path, kShape);
    return std::nullopt;
  }
  std::array<double, 6> v{};
  bool ok = true;
  for (std::size_t k = 0; k < node.size(); ++k) {
    auto x = quantityNode(reader,
                          node[k],
                          fmt::format("{}[{}]", path, k),
                          dims::kInertia,
                          k < 3 ? Bound::kNonNegative : Bound::kAny);
    ok = ok && x.has_value();
    v[k] = x.value_or(0.0);
  }
  if (!ok) return std::nullopt;
  Matrix3 inertia_matrix;
  inertia_matrix << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  const Eigen::SelfAdjointEigenSolver<Matrix3> solver(inertia_matrix);
  const Vector3 p = solver.eigenvalues();  // ascending
  const double tol = 1e-9 * std::max(1e-12, p.cwiseAbs().maxCoeff());
  if (p(0) < -tol || p(0) + p(1) < p(2) - tol) {
    reader.failValue(node,
                     path,
                     "a physical inertia: principal moments >= 0 satisfying the triangle "
                     "inequality I1 + I2 >= I3");
    return std::nullopt;
  }
  return inertia_matrix;
}

void parseRigidBody(Reader& reader,
                    const YAML::Node& node,
                    const std::string& path,
                    std::size_t index,
                    const std::vector<std::string>& segment_names,
                    RigidBodyDescription& b,
                    ItemMarks& marks) {
  MapView map(reader, node, path, {"name", "segment", "mass", "com", "inertia"});
  if (!itemName(reader, map, fmt::format("body{}", index), b.name, marks)) return;
  b.segment = reference(reader, map, "segment", "segment", segment_names).value_or(-1);
  b.mass = quantity(reader, map, "mass", dims::kMass, Bound::kPositive).value_or(0);
  if (b.mass > plausible::kBodyMass.hi) {
    reader.failValue(map.find("mass")->value,
                     map.childPath("mass"),
                     fmt::format("a mass > 0 kg and <= {:g} kg (plausible range, docs/model.md §8)",
                                 plausible::kBodyMass.hi));
  }
  if (const Entry* e = map.lookup("com", true, "a list of 3 lengths")) {
    if (auto c = vector3(reader, e->value, map.childPath("com"), dims::kLength, Bound::kAny)) {
      if (c->norm() > plausible::kMaxBodyOffset) {
        reader.failValue(e->value,
                         map.childPath("com"),
                         fmt::format("a centre of mass within {:g} m of the tip (plausible range, "
                                     "docs/model.md §8)",
                                     plausible::kMaxBodyOffset));
      } else {
        b.com = *c;
      }
    }
  }
  if (const Entry* e = map.lookup("inertia", true, "a list of moments of inertia")) {
    if (auto i = inertia(reader, e->value, map.childPath("inertia"))) b.inertia = *i;
  }
}

void parseTendon(Reader& reader,
                 const YAML::Node& node,
                 const std::string& path,
                 std::size_t index,
                 const RobotDescription& robot,
                 const std::vector<std::string>& segment_names,
                 const std::vector<std::string>& motor_names,
                 TendonDescription& t,
                 ItemMarks& marks) {
  MapView map(reader, node, path, {"name", "segment", "offset", "min_tension", "motor"});
  if (!itemName(reader, map, fmt::format("tendon{}", index), t.name, marks)) return;
  t.segment = reference(reader, map, "segment", "segment", segment_names).value_or(-1);
  if (t.segment >= 0) {
    const auto& s = robot.segments[static_cast<std::size_t>(t.segment)];
    if (!s.actuated) {
      reader.failValue(
          map.find("segment")->value,
          map.childPath("segment"),
          fmt::format(
              "an actuated segment (segments[{}] '{}' has actuated: false)", t.segment, s.name));
    }
  }
  if (const Entry* e = map.lookup("offset", true, "a list [d_x, d_y] of 2 lengths")) {
    const std::array<Dimension, 2> entry_dims{dims::kLength, dims::kLength};
    auto v = quantityList(
        reader, e->value, map.childPath("offset"), entry_dims, Bound::kAny, "lengths [d_x, d_y]");
    if (v) t.offset = Eigen::Vector2d((*v)[0], (*v)[1]);
  }
  t.min_tension =
      quantity(reader, map, "min_tension", dims::kForce, Bound::kNonNegative).value_or(0);
  t.motor = reference(reader, map, "motor", "motor", motor_names).value_or(-1);
}

void parseImu(Reader& reader,
              const YAML::Node& node,
              const std::string& path,
              std::size_t index,
              const std::vector<std::string>& segment_names,
              ImuDescription& imu,
              ItemMarks& marks) {
  MapView map(reader, node, path, {"name", "segment", "mount"});
  if (!itemName(reader, map, fmt::format("imu{}", index), imu.name, marks)) return;
  imu.segment = reference(reader, map, "segment", "segment", segment_names).value_or(-1);
  if (const Entry* e = map.lookup("mount", false, "a rotation")) {
    if (auto q = rotation(reader, e->value, map.childPath("mount"))) imu.mount = *q;
  }
}

void parseWorkspace(Reader& reader, const MapView& top, RobotDescription& robot) {
  const Entry* e =
      top.lookup("workspace", true, "a map with keys max_bending, min_elongation, max_elongation");
  if (e == nullptr) return;
  MapView map(reader, e->value, "workspace", {"max_bending", "min_elongation", "max_elongation"});
  if (!map.valid()) return;
  if (auto b = quantity(reader, map, "max_bending", dims::kAngle, Bound::kPositive)) {
    if (*b > std::numbers::pi) {
      reader.failValue(
          map.find("max_bending")->value, map.childPath("max_bending"), "an angle in (0, pi] rad");
    } else {
      robot.limits.max_bending = *b;
    }
  }
  if (auto lo = quantity(reader, map, "min_elongation", dims::kLength, Bound::kNonPositive)) {
    robot.limits.min_elongation = *lo;
    for (std::size_t i = 0; i < robot.segments.size(); ++i) {
      const double l0 = robot.segments[i].rest_length;
      if (l0 > 0.0 && !(*lo > -l0)) {
        reader.failValue(map.find("min_elongation")->value,
                         map.childPath("min_elongation"),
                         fmt::format("a length > -rest_length of every segment (> {} m for "
                                     "segments[{}])",
                                     -l0,
                                     i));
        break;
      }
    }
  }
  if (auto hi = quantity(reader, map, "max_elongation", dims::kLength, Bound::kNonNegative)) {
    robot.limits.max_elongation = *hi;
  }
}

template <class Item>
void checkUniqueNames(Reader& reader,
                      std::string_view key,
                      const std::vector<Item>& items,
                      const std::vector<ItemMarks>& marks) {
  for (std::size_t j = 0; j < items.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (!items[j].name.empty() && items[i].name == items[j].name) {
        reader.fail(marks[j].name,
                    fmt::format("{}[{}].name", key, j),
                    fmt::format("value {}", items[j].name),
                    fmt::format("a name not used by {}[{}]", key, i));
        break;
      }
    }
  }
}

/// The list `key` of the top-level map, each item parsed by `parse`; then no two items may share a
/// name.
template <class Item, class Parse>
void parseList(Reader& reader,
               const MapView& top,
               std::string_view key,
               bool required,
               std::string_view what,
               std::vector<Item>& items,
               std::vector<ItemMarks>& marks,
               Parse&& parse) {
  const auto node = list(reader, top, key, required, what);
  if (!node) return;
  items.resize(node->size());
  marks.resize(node->size());
  for (std::size_t i = 0; i < node->size(); ++i) {
    parse((*node)[i], fmt::format("{}[{}]", key, i), i, items[i], marks[i]);
  }
  checkUniqueNames(reader, key, items, marks);
}

std::vector<std::string> namesOf(const auto& items) {
  std::vector<std::string> names;
  for (const auto& item : items) names.push_back(item.name);
  return names;
}

void parseRobot(Reader& reader, const YAML::Node& root, RobotDescription& robot) {
  MapView top(reader,
              root,
              "",
              {"name",
               "description",
               "gravity",
               "base",
               "segments",
               "rigid_bodies",
               "tendons",
               "motors",
               "imus",
               "workspace",
               "quadrature_points"});
  if (!top.valid()) return;

  if (auto name = text(reader, top, "name", true)) robot.name = *name;
  (void)text(reader, top, "description", false);
  if (const Entry* e = top.lookup("gravity", true, "a list of 3 accelerations")) {
    if (auto g = vector3(reader, e->value, "gravity", dims::kAcceleration, Bound::kAny)) {
      if (g->norm() > plausible::kMaxGravity) {
        reader.failValue(e->value,
                         "gravity",
                         fmt::format("an acceleration of norm <= {:g} m/s^2 (plausible range, "
                                     "docs/model.md §8)",
                                     plausible::kMaxGravity));
      } else {
        robot.gravity = *g;
      }
    }
  }
  if (const Entry* e = top.lookup("base", false, "a transform")) {
    if (auto t = transform(reader, e->value, "base")) robot.base = *t;
  }

  std::vector<ItemMarks> segment_marks;
  parseList(reader,
            top,
            "segments",
            true,
            "segments",
            robot.segments,
            segment_marks,
            [&](const YAML::Node& n, const std::string& p, std::size_t i, auto& s, auto& m) {
              parseSegment(reader, n, p, i, s, m);
            });
  const auto segment_names = namesOf(robot.segments);

  std::vector<ItemMarks> motor_marks;
  parseList(reader,
            top,
            "motors",
            false,
            "motors",
            robot.motors,
            motor_marks,
            [&](const YAML::Node& n, const std::string& p, std::size_t i, auto& m, auto& mk) {
              parseMotor(reader, n, p, i, m, mk);
            });
  // Duplicate IDs among the entries that are maps with an id (the others are reported already).
  const auto idNode = [&](std::size_t k) -> YAML::Node {
    const YAML::Node item = top.find("motors")->value[k];
    return item.IsMap() ? item["id"] : YAML::Node();
  };
  for (std::size_t j = 0; j < robot.motors.size(); ++j) {
    const YAML::Node id_node = idNode(j);
    if (!id_node.IsDefined() || !id_node) continue;
    for (std::size_t i = 0; i < j; ++i) {
      if (!idNode(i)) continue;
      if (robot.motors[j].id >= 0 && robot.motors[i].id == robot.motors[j].id) {
        reader.fail(id_node.Mark(),
                    fmt::format("motors[{}].id", j),
                    fmt::format("value {}", robot.motors[j].id),
                    fmt::format("a bus ID not used by another motor (motors[{}] has ID {})",
                                i,
                                robot.motors[i].id));
        break;
      }
    }
  }
  const auto motor_names = namesOf(robot.motors);

  std::vector<ItemMarks> tendon_marks;
  parseList(reader,
            top,
            "tendons",
            false,
            "tendons",
            robot.tendons,
            tendon_marks,
            [&](const YAML::Node& n, const std::string& p, std::size_t i, auto& t, auto& m) {
              parseTendon(reader, n, p, i, robot, segment_names, motor_names, t, m);
            });
  for (std::size_t j = 0; j < robot.tendons.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (robot.tendons[j].motor >= 0 && robot.tendons[i].motor == robot.tendons[j].motor) {
        const YAML::Node motor_node = top.find("tendons")->value[j]["motor"];
        reader.failValue(motor_node,
                         fmt::format("tendons[{}].motor", j),
                         fmt::format("a motor not driving another tendon (tendons[{}] uses "
                                     "motors[{}])",
                                     i,
                                     robot.tendons[i].motor));
        break;
      }
    }
  }

  std::vector<ItemMarks> body_marks;
  parseList(reader,
            top,
            "rigid_bodies",
            false,
            "rigid bodies",
            robot.rigid_bodies,
            body_marks,
            [&](const YAML::Node& n, const std::string& p, std::size_t i, auto& b, auto& m) {
              parseRigidBody(reader, n, p, i, segment_names, b, m);
            });

  std::vector<ItemMarks> imu_marks;
  parseList(reader,
            top,
            "imus",
            false,
            "IMUs",
            robot.imus,
            imu_marks,
            [&](const YAML::Node& n, const std::string& p, std::size_t i, auto& imu, auto& m) {
              parseImu(reader, n, p, i, segment_names, imu, m);
            });

  parseWorkspace(reader, top, robot);
  if (top.find("quadrature_points") != nullptr) {
    if (auto n =
            integer(reader, top, "quadrature_points", kMinQuadraturePoints, kMaxQuadraturePoints)) {
      robot.quadrature_points = static_cast<int>(*n);
    }
  }

  // Segment-level cross checks (actuation).
  for (std::size_t i = 0; i < robot.segments.size(); ++i) {
    const auto& s = robot.segments[i];
    if (!s.actuated || !segment_marks[i].actuated) continue;
    const bool has_tendon =
        std::any_of(robot.tendons.begin(), robot.tendons.end(), [i](const TendonDescription& t) {
          return t.segment == static_cast<int>(i);
        });
    if (!has_tendon) {
      reader.failValue(segment_marks[i].actuated,
                       fmt::format("segments[{}].actuated", i),
                       "false for a segment that no tendon ends at (add a tendon or set "
                       "actuated: false)");
    }
    // Decision (robots/README.md): a frozen bending coordinate on an actuated segment is
    // rejected: the tendon moments on it would vanish into a constraint. A frozen δL is allowed.
    if ((s.frozen[0] || s.frozen[1]) && segment_marks[i].frozen) {
      reader.failValue(segment_marks[i].frozen,
                       fmt::format("segments[{}].frozen", i),
                       "no frozen bending coordinate (dx, dy) on an actuated segment: only dL "
                       "may be frozen where tendons act");
    }
  }
}

}  // namespace

Expected<RobotDescription> parseRobotYaml(const std::string& text, const std::string& source_name) {
  RobotDescription robot;
  robot.source = source_name;
  Reader reader(source_name, yaml_reader::kConfigFileStyle);
  try {
    const YAML::Node root = YAML::Load(text);
    parseRobot(reader, root, robot);
  } catch (const YAML::ParserException& e) {
    return Error{fmt::format(
        "{}:{}:{}: YAML syntax error: {}", source_name, e.mark.line + 1, e.mark.column + 1, e.msg)};
  } catch (const std::exception& e) {
    return Error{fmt::format("{}: cannot read the robot file: {}", source_name, e.what())};
  }
  if (!reader.ok()) return reader.error();
  return robot;
}

Expected<RobotDescription> parseRobotFile(const std::string& path) {
  auto text = readFileBounded(path, kMaxYamlFileBytes, "robot file");
  if (!text) return text.error();
  return parseRobotYaml(*text, path);
}

Expected<RobotDescription> loadRobot(const std::string& name_or_path) {
  for (const auto& r : detail::embeddedRobots()) {
    if (r.name != nullptr && name_or_path == r.name) return parseRobotYaml(r.text, r.source);
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_path, ec)) {
    std::string builtins;
    for (const auto& n : listBuiltinRobots()) builtins += (builtins.empty() ? "" : ", ") + n;
    return Error{fmt::format(
        "robot '{}': not a built-in robot ({}) and not a readable file", name_or_path, builtins)};
  }
  return parseRobotFile(name_or_path);
}

std::vector<std::string> listBuiltinRobots() {
  std::vector<std::string> names;
  for (const auto& r : detail::embeddedRobots()) {
    if (r.name != nullptr) names.emplace_back(r.name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::optional<std::string_view> builtinRobotYaml(std::string_view name) {
  for (const auto& r : detail::embeddedRobots()) {
    if (r.name != nullptr && name == r.name) return std::string_view(r.text);
  }
  return std::nullopt;
}

}  // namespace softshape
