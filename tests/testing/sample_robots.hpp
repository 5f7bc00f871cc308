#pragma once
// Robots built in code for tests (independent of the YAML files): Table II values of the thesis.

#include <cmath>
#include <numbers>
#include <string>

#include "softshape/model/description.hpp"

namespace softshape::testing {

inline SegmentDescription tableTwoSegment(bool second) {
  SegmentDescription s;
  s.name = second ? "S2" : "S1";
  s.rest_length = second ? 0.3 : 0.095;
  s.radius = 0.0325;
  s.mass = second ? 0.639 : 0.340;
  s.youngs_modulus = second ? 2.01e5 : 3.67e5;
  s.damping_eta = second ? 0.191 : 0.854;
  s.actuated = !second;
  return s;
}

/// A Dynamixel XH430-W350 on a 10 mm spool (the built-in robots' values).
inline MotorDescription sampleXh430(int id) {
  MotorDescription m;
  m.name = "M" + std::to_string(id);
  m.id = id;
  m.spool_radius = 0.01;
  m.torque_constant = 2.6;
  m.current_unit = 2.69e-3;
  m.current_limit = 648;
  m.speed_limit = 30.0 * 2.0 * 3.14159265358979323846 / 60.0;  // no-load speed at 12 V
  m.stall_torque = 3.4;                                        // at 12 V
  m.direction = 1;
  return m;
}

/// SV1: S1 alone with its platform (0.203 kg disc), four quadrant tendons and their motors.
inline RobotDescription sampleSv1() {
  RobotDescription d;
  d.name = "sv1-test";
  d.segments.push_back(tableTwoSegment(false));
  RigidBodyDescription platform;
  platform.name = "platform";
  platform.segment = 0;
  platform.mass = 0.203;
  const double r = 0.0325;
  platform.inertia =
      Eigen::Vector3d(0.203 * r * r / 4, 0.203 * r * r / 4, 0.203 * r * r / 2).asDiagonal();
  d.rigid_bodies.push_back(platform);
  const double dd = 0.02;
  const double sx[4] = {1, 1, -1, -1};
  const double sy[4] = {1, -1, 1, -1};
  for (int j = 0; j < 4; ++j) {
    TendonDescription t;
    t.segment = 0;
    t.offset = Eigen::Vector2d(sx[j] * dd, sy[j] * dd);
    t.min_tension = 0.5;
    t.motor = j;
    d.tendons.push_back(t);
    d.motors.push_back(sampleXh430(j + 1));
  }
  return d;
}

/// SV2: SV1 plus the passive S2 with δL frozen, mounted 10 mm above the platform.
inline RobotDescription sampleSv2() {
  RobotDescription d = sampleSv1();
  d.name = "sv2-test";
  SegmentDescription s2 = tableTwoSegment(true);
  s2.frozen = {false, false, true};
  s2.mount.translation = Eigen::Vector3d(0, 0, 0.01);
  d.segments.push_back(s2);
  return d;
}

/// A uniform N-segment chain (for scaling and property sweeps); all actuated, nothing frozen.
inline RobotDescription sampleChain(int n, double length = 0.1) {
  RobotDescription d;
  d.name = "chain" + std::to_string(n);
  for (int i = 0; i < n; ++i) {
    SegmentDescription s = tableTwoSegment(false);
    s.name = "S" + std::to_string(i + 1);
    s.rest_length = length;
    s.mass = 0.3;
    s.actuated = true;
    d.segments.push_back(s);
  }
  return d;
}

}  // namespace softshape::testing
