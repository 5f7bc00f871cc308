#pragma once
// Synthetic sensors for the sensing tests: quaternions from forwardKinematics of a model with known
// IMU mounts and per-IMU world frames.

#include <random>
#include <vector>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/so3.hpp"
#include "softshape/sensing/imu.hpp"

#include "../actuation/actuation_test_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape::testing {

inline Matrix3 randomRotation(std::mt19937_64& rng, double max_angle = 3.0) {
  Vector3 w = uniformVector(rng, 3, -1.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, max_angle);
  return math::expSO3(w.normalized() * angle(rng));
}

inline Quaternion toQuaternion(const Matrix3& R) {
  return Quaternion(R).normalized();
}

/// The hidden truth of a sensor setup.
struct ImuTruth {
  std::vector<Matrix3> fused_world;  ///< Y_k = R_fusedworld_k,world
  std::vector<Matrix3> tip_imu;      ///< R_tip_imu (the physical mount)
};

/// SV2 with a rotated, offset mount between S1 and S2, a tilted base and the devices.
inline RobotDescription sv2WithRotatedMount(std::mt19937_64& rng) {
  RobotDescription d = sampleSv2WithDevices();
  d.segments[1].mount.rotation = toQuaternion(randomRotation(rng, 0.8));
  d.segments[1].mount.translation = Eigen::Vector3d(0.003, -0.002, 0.012);
  d.base.rotation = toQuaternion(randomRotation(rng, 0.5));
  return d;
}

inline ImuTruth randomImuTruth(std::mt19937_64& rng, std::size_t n) {
  ImuTruth t;
  for (std::size_t k = 0; k < n; ++k) {
    t.fused_world.push_back(randomRotation(rng));
    t.tip_imu.push_back(randomRotation(rng));
  }
  return t;
}

/// Calibration equal to the truth: W_k = Y_k R_world_base, M_k = R_tip_imuᵀ.
inline ImuCalibration trueCalibration(const Model& model, const ImuTruth& t) {
  ImuCalibration c;
  for (std::size_t k = 0; k < t.tip_imu.size(); ++k) {
    c.world_base.push_back(t.fused_world[k] * model.base.linear());
    c.imu_tip.push_back(t.tip_imu[k].transpose());
  }
  return c;
}

/// IMU quaternions (w, x, y, z) for configuration q.
inline Matrix4X imuQuaternions(const Model& model,
                               Data& data,
                               const VectorX& q,
                               const ImuTruth& t) {
  forwardKinematics(model, data, q);
  Matrix4X out(4, static_cast<Index>(t.tip_imu.size()));
  for (std::size_t k = 0; k < t.tip_imu.size(); ++k) {
    const int seg = model.imus[k].segment;
    const Matrix3 Q =
        t.fused_world[k] * data.segment_tip[static_cast<std::size_t>(seg)].linear() * t.tip_imu[k];
    const Quaternion qq = toQuaternion(Q);
    out.col(static_cast<Index>(k)) << qq.w(), qq.x(), qq.y(), qq.z();
  }
  return out;
}

/// Random configuration with |Δ| <= max_bend per segment and δL in ±5 mm.
inline VectorX randomConfiguration(const Model& model, std::mt19937_64& rng, double max_bend) {
  VectorX q(model.nq);
  std::uniform_real_distribution<double> bend(-max_bend / std::sqrt(2.0),
                                              max_bend / std::sqrt(2.0));
  std::uniform_real_distribution<double> elong(-0.005, 0.005);
  for (int k = 0; k < model.nq; ++k) q[k] = !model.isAngle(k) ? elong(rng) : bend(rng);
  return q;
}

}  // namespace softshape::testing
