#pragma once
// Robots for the actuation tests: one actuated segment with a chosen tendon layout and motors.

#include <cmath>
#include <numbers>
#include <vector>

#include "softshape/model/model.hpp"

#include "sample_robots.hpp"

namespace softshape::testing {

/// sample_robots.hpp's XH430 with the speed limit these tests were written for [rad/s].
inline MotorDescription xh430Motor(int id) {
  MotorDescription m = sampleXh430(id);
  m.speed_limit = 3.35;
  return m;
}

/// One actuated segment with tendons at the given offsets [m], pretension fmin [N].
inline RobotDescription segmentWithTendons(const std::vector<Eigen::Vector2d>& offsets,
                                           double fmin,
                                           bool freeze_elongation = false) {
  RobotDescription d;
  d.name = "layout-test";
  SegmentDescription s = tableTwoSegment(false);
  s.frozen = {false, false, freeze_elongation};
  d.segments.push_back(s);
  for (std::size_t j = 0; j < offsets.size(); ++j) {
    TendonDescription t;
    t.name = "T" + std::to_string(j);
    t.segment = 0;
    t.offset = offsets[j];
    t.min_tension = fmin;
    t.motor = static_cast<int>(j);
    d.tendons.push_back(t);
    d.motors.push_back(xh430Motor(static_cast<int>(j) + 1));
  }
  return d;
}

/// n tendons at radius r, angles ψ0 + 2πk/n (ψ0 in rad).
inline std::vector<Eigen::Vector2d> polygonOffsets(int n, double r, double psi0) {
  std::vector<Eigen::Vector2d> out;
  for (int k = 0; k < n; ++k) {
    const double a = psi0 + 2.0 * std::numbers::pi * k / n;
    out.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return out;
}

inline std::vector<Eigen::Vector2d> quadrantOffsets(double d) {
  return {{d, d}, {d, -d}, {-d, d}, {-d, -d}};
}

/// SV2 as in sample_robots.hpp plus four XH430 motors and one IMU per segment tip.
inline RobotDescription sampleSv2WithDevices() {
  RobotDescription d = sampleSv2();
  d.motors.clear();
  for (int j = 0; j < 4; ++j) d.motors.push_back(xh430Motor(j + 1));
  for (int i = 0; i < 2; ++i) {
    ImuDescription imu;
    imu.name = "imu_S" + std::to_string(i + 1);
    imu.segment = i;
    d.imus.push_back(imu);
  }
  return d;
}

}  // namespace softshape::testing
