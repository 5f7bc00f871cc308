#include "softshape/model/model.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <sstream>

#include "softshape/math/quadrature.hpp"
#include "softshape/model/validity.hpp"

namespace softshape {
namespace {

std::string where(const RobotDescription& d, const std::string& field) {
  return (d.source.empty() ? std::string("robot") : d.source) + ": field '" + field + "'";
}

bool finitePositive(double x) {
  return std::isfinite(x) && x > 0.0;
}

std::string num(double x) {
  std::ostringstream os;
  os.precision(6);
  os << x;
  return os.str();
}

/// "a.b..c.d <unit> (plausible range, docs/model.md §8)".
std::string range(const ParameterRange& r, const std::string& unit) {
  return (r.lo_open ? "(" + num(r.lo) + ", " + num(r.hi) + "]" : num(r.lo) + ".." + num(r.hi)) +
         " " + unit + " (plausible range, docs/model.md §8)";
}

/// An Error unless value lies in r: "<where>: value <v> <unit>: expected <range> <unit>".
Status inRange(const RobotDescription& d,
               const std::string& field,
               double value,
               const ParameterRange& r,
               const std::string& unit) {
  if (r.contains(value)) return Status::ok();
  return Error{where(d, field) + ": value " + num(value) + " " + unit + ": expected " +
               range(r, unit)};
}

/// The motors of the one motor model: constants validated, each motor winding at most one tendon.
Status compileMotors(const RobotDescription& d, Model& m) {
  for (std::size_t i = 0; i < d.motors.size(); ++i) {
    const MotorDescription& md = d.motors[i];
    const std::string f = "motors[" + std::to_string(i) + "]";
    if (!finitePositive(md.spool_radius))
      return Error{where(d, f + ".spool_radius") + ": value " + num(md.spool_radius) +
                   " m: expected > 0 m"};
    if (!finitePositive(md.torque_constant))
      return Error{where(d, f + ".torque_constant") + ": value " + num(md.torque_constant) +
                   " N*m/A: expected > 0 N*m/A"};
    if (!finitePositive(md.current_unit))
      return Error{where(d, f + ".current_unit") + ": value " + num(md.current_unit) +
                   " A: expected > 0 A"};
    if (md.current_limit <= 0)
      return Error{where(d, f + ".current_limit") + ": value " + std::to_string(md.current_limit) +
                   " LSB: expected > 0 LSB"};
    if (!std::isfinite(md.speed_limit) || md.speed_limit < 0.0)
      return Error{where(d, f + ".speed_limit") + ": value " + num(md.speed_limit) +
                   " rad/s: expected >= 0 rad/s"};
    if (!std::isfinite(md.stall_torque) || md.stall_torque < 0.0)
      return Error{where(d, f + ".stall_torque") + ": value " + num(md.stall_torque) +
                   " N*m: expected >= 0 N*m"};
    if (md.direction != 1 && md.direction != -1)
      return Error{where(d, f + ".direction") + ": value " + std::to_string(md.direction) +
                   ": expected +1 or -1"};
    MotorModel motor;
    motor.name = md.name;
    motor.id = md.id;
    motor.spool_radius = md.spool_radius;
    motor.torque_constant = md.torque_constant;
    motor.current_unit = md.current_unit;
    motor.current_limit = md.current_limit;
    motor.speed_limit = md.speed_limit;
    motor.stall_torque = md.stall_torque;
    motor.direction = md.direction;
    m.motors.push_back(motor);
  }
  for (std::size_t j = 0; j < m.tendons.size(); ++j) {
    const int k = m.tendons[j].motor;
    const std::string f = "tendons[" + std::to_string(j) + "].motor";
    if (k < 0) continue;
    if (k >= static_cast<int>(m.motors.size()))
      return Error{where(d, f) + ": value " + std::to_string(k) +
                   ": expected a motor index in 0.." +
                   std::to_string(static_cast<int>(m.motors.size()) - 1)};
    MotorModel& motor = m.motors[static_cast<std::size_t>(k)];
    if (motor.tendon >= 0)
      return Error{where(d, f) + ": motor " + std::to_string(k) + " already drives tendons[" +
                   std::to_string(motor.tendon) + "]: expected one tendon per motor"};
    motor.tendon = static_cast<int>(j);
  }
  return Status::ok();
}

}  // namespace

std::string Model::coordinateName(int k) const {
  static const char* kKinds[] = {"dx", "dy", "dL"};
  const auto idx = static_cast<std::size_t>(k);
  return segments[static_cast<std::size_t>(coordinate_segment[idx])].name + "." +
         kKinds[static_cast<std::size_t>(coordinate_kind[idx])];
}

Expected<Model> buildModel(const RobotDescription& d) {
  Model m;
  m.name = d.name;
  m.description = d;
  m.source = d.source.empty() ? std::string("built-in") : d.source;
  m.limits = d.limits;
  if (d.segments.empty()) return Error{where(d, "segments") + ": expected at least one segment"};
  if (!d.gravity.allFinite() || d.gravity.norm() > plausible::kMaxGravity)
    return Error{where(d, "gravity") +
                 ": expected a finite vector of norm <= " + num(plausible::kMaxGravity) + " m/s^2"};
  if (d.quadrature_points < 2 || d.quadrature_points > 32) {
    return Error{where(d, "quadrature_points") + ": value " + std::to_string(d.quadrature_points) +
                 ": expected an integer in 2..32"};
  }
  m.gravity = d.gravity;
  m.base = d.base.isometry();
  const auto rule = math::gaussLegendre01(d.quadrature_points);
  m.quadrature_nodes = rule.nodes;
  m.quadrature_weights = rule.weights;

  int index = 0;
  for (std::size_t i = 0; i < d.segments.size(); ++i) {
    const SegmentDescription& s = d.segments[i];
    const std::string f = "segments[" + std::to_string(i) + "]";
    if (auto st = inRange(d, f + ".rest_length", s.rest_length, plausible::kRestLength, "m"); !st)
      return Error{st.message()};
    if (auto st = inRange(d, f + ".radius", s.radius, plausible::kRadius, "m"); !st)
      return Error{st.message()};
    if (!std::isfinite(s.mass) || s.mass < 0.0)
      return Error{where(d, f + ".mass") + ": value " + num(s.mass) + " kg: expected >= 0 kg"};
    // A massless segment is allowed (tests, kinematics only); a heavy one has a plausible density.
    const double density = s.mass / (std::numbers::pi * s.radius * s.radius * s.rest_length);
    if (s.mass > 0.0 && !plausible::kDensity.contains(density))
      return Error{where(d, f + ".mass") + ": value " + num(s.mass) + " kg (density " +
                   num(density) + " kg/m^3): expected a density mass / (pi r^2 L0) in " +
                   range(plausible::kDensity, "kg/m^3")};
    SegmentModel seg;
    seg.name = s.name.empty() ? "S" + std::to_string(i + 1) : s.name;
    seg.rest_length = s.rest_length;
    seg.radius = s.radius;
    seg.mass = s.mass;
    seg.director_weight = s.mass * s.radius * s.radius / 4.0;
    const double area = std::numbers::pi * s.radius * s.radius;
    const double second_moment = std::numbers::pi * std::pow(s.radius, 4) / 4.0;
    if (s.stiffness_diagonal) {
      for (int k = 0; k < 3; ++k) {
        if (!plausible::kStiffnessEntry.contains((*s.stiffness_diagonal)[k]))
          return Error{where(d, f + ".stiffness[" + std::to_string(k) + "]") + ": value " +
                       num((*s.stiffness_diagonal)[k]) + ": expected " +
                       range(plausible::kStiffnessEntry, k < 2 ? "N*m/rad" : "N/m")};
      }
      seg.stiffness = *s.stiffness_diagonal;
    } else {
      if (auto st =
              inRange(d, f + ".youngs_modulus", s.youngs_modulus, plausible::kYoungsModulus, "Pa");
          !st)
        return Error{st.message()};
      const double bend = s.youngs_modulus * second_moment / s.rest_length;
      seg.stiffness = Vector3(bend, bend, s.youngs_modulus * area / s.rest_length);
    }
    seg.youngs_modulus = s.youngs_modulus;
    if (s.damping_eta.has_value() == s.damping_diagonal.has_value())
      return Error{where(d, f + ".damping") +
                   ": expected exactly one of eta [s] (Kelvin-Voigt) or an explicit diagonal"};
    if (s.damping_eta) {
      if (auto st = inRange(d, f + ".damping.eta", *s.damping_eta, plausible::kDampingTime, "s");
          !st)
        return Error{st.message()};
      seg.damping = *s.damping_eta * seg.stiffness;
      seg.damping_eta = *s.damping_eta;
    } else {
      for (int k = 0; k < 3; ++k) {
        if (!plausible::kDampingEntry.contains((*s.damping_diagonal)[k]))
          return Error{where(d, f + ".damping.diagonal[" + std::to_string(k) + "]") + ": value " +
                       num((*s.damping_diagonal)[k]) + ": expected " +
                       range(plausible::kDampingEntry, k < 2 ? "N*m*s/rad" : "N*s/m")};
      }
      seg.damping = *s.damping_diagonal;
    }
    seg.actuated = s.actuated;
    seg.mount = s.mount.isometry();
    seg.first_index = index;
    for (int k = 0; k < 3; ++k) {
      if (s.frozen[static_cast<std::size_t>(k)]) continue;
      seg.q_index[static_cast<std::size_t>(k)] = index;
      m.coordinate_segment.push_back(static_cast<int>(i));
      m.coordinate_kind.push_back(static_cast<CoordinateKind>(k));
      (s.actuated ? m.actuated_indices : m.unactuated_indices).push_back(index);
      ++index;
    }
    seg.num_coordinates = index - seg.first_index;
    m.segments.push_back(seg);
  }
  m.nq = index;
  m.num_segments = static_cast<int>(m.segments.size());
  if (m.nq == 0)
    return Error{where(d, "segments") + ": every coordinate is frozen: expected nq >= 1"};
  m.stiffness.resize(m.nq);
  m.damping.resize(m.nq);
  for (const auto& seg : m.segments) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (seg.q_index[k] < 0) continue;
      m.stiffness[seg.q_index[k]] = seg.stiffness[static_cast<Index>(k)];
      m.damping[seg.q_index[k]] = seg.damping[static_cast<Index>(k)];
    }
  }

  for (std::size_t b = 0; b < d.rigid_bodies.size(); ++b) {
    const RigidBodyDescription& rb = d.rigid_bodies[b];
    const std::string f = "rigid_bodies[" + std::to_string(b) + "]";
    if (rb.segment < 0 || rb.segment >= m.num_segments)
      return Error{where(d, f + ".segment") + ": value " + std::to_string(rb.segment) +
                   ": expected a segment index in 0.." + std::to_string(m.num_segments - 1)};
    if (auto st = inRange(d, f + ".mass", rb.mass, plausible::kBodyMass, "kg"); !st)
      return Error{st.message()};
    if (!rb.com.allFinite() || !rb.inertia.allFinite() || rb.com.norm() > plausible::kMaxBodyOffset)
      return Error{where(d, f) + ": expected a finite com [m] within " +
                   num(plausible::kMaxBodyOffset) + " m of the tip and a finite inertia [kg*m^2]"};
    // Second moment S = ½ tr(I) 1 − I about the CoM; kinetic energy ½ Σ_a λ_a |ḋ_a|².
    const Matrix3 I = 0.5 * (rb.inertia + rb.inertia.transpose());
    const Matrix3 S = 0.5 * I.trace() * Matrix3::Identity() - I;
    Eigen::SelfAdjointEigenSolver<Matrix3> eig(S);
    const double scale = std::max(1e-300, I.trace());
    if (eig.eigenvalues().minCoeff() < -1e-9 * scale)
      return Error{where(d, f + ".inertia") +
                   ": not a physical inertia (violates the triangle inequality I_a + I_b >= I_c)"};
    RigidBodyModel body;
    body.name = rb.name;
    body.segment = rb.segment;
    body.mass = rb.mass;
    body.com = rb.com;
    body.directors = eig.eigenvectors();
    body.director_weights = eig.eigenvalues().cwiseMax(0.0);
    m.bodies.push_back(body);
  }

  m.tendon_jacobian = MatrixX::Zero(m.nq, static_cast<Index>(d.tendons.size()));
  for (std::size_t j = 0; j < d.tendons.size(); ++j) {
    const TendonDescription& t = d.tendons[j];
    const std::string f = "tendons[" + std::to_string(j) + "]";
    if (t.segment < 0 || t.segment >= m.num_segments)
      return Error{where(d, f + ".segment") + ": value " + std::to_string(t.segment) +
                   ": expected a segment index in 0.." + std::to_string(m.num_segments - 1)};
    const SegmentModel& seg = m.segments[static_cast<std::size_t>(t.segment)];
    if (!seg.actuated)
      return Error{where(d, f + ".segment") + ": segment '" + seg.name +
                   "' is passive (actuated: false): expected a tendon on an actuated segment"};
    if (!t.offset.allFinite() || t.offset.norm() >= seg.radius)
      return Error{where(d, f + ".offset") + ": |d| = " + num(t.offset.norm()) +
                   " m: expected finite and inside the radius " + num(seg.radius) + " m"};
    const Index col = static_cast<Index>(j);
    if (seg.q_index[0] >= 0) m.tendon_jacobian(seg.q_index[0], col) = t.offset.x();
    if (seg.q_index[1] >= 0) m.tendon_jacobian(seg.q_index[1], col) = t.offset.y();
    if (seg.q_index[2] >= 0) m.tendon_jacobian(seg.q_index[2], col) = -1.0;
    m.tendons.push_back({t.name, t.segment, t.offset, t.min_tension, t.motor});
  }
  if (auto st = compileMotors(d, m); !st) return Error{st.message()};
  for (std::size_t i = 0; i < d.imus.size(); ++i) {
    const ImuDescription& imu = d.imus[i];
    if (imu.segment < 0 || imu.segment >= m.num_segments)
      return Error{where(d, "imus[" + std::to_string(i) + "].segment") + ": value " +
                   std::to_string(imu.segment) + ": expected a segment index in 0.." +
                   std::to_string(m.num_segments - 1)};
    m.imus.push_back({imu.name, imu.segment, imu.mount.normalized()});
  }
  return m;
}

VectorX packCoordinates(const Model& model, const std::vector<Vector3>& per_segment) {
  SOFTSHAPE_DEMAND(per_segment.size() == model.segments.size());
  VectorX q(model.nq);
  for (std::size_t i = 0; i < model.segments.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      const int idx = model.segments[i].q_index[k];
      if (idx >= 0) q[idx] = per_segment[i][static_cast<Index>(k)];
    }
  }
  return q;
}

std::vector<Vector3> unpackCoordinates(const Model& model, const ConstVectorRef& q) {
  SOFTSHAPE_DEMAND(q.size() == model.nq);
  std::vector<Vector3> out(model.segments.size(), Vector3::Zero());
  for (std::size_t i = 0; i < model.segments.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      const int idx = model.segments[i].q_index[k];
      if (idx >= 0) out[i][static_cast<Index>(k)] = q[idx];
    }
  }
  return out;
}

}  // namespace softshape
