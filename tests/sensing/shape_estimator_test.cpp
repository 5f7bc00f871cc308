#include "softshape/sensing/shape_estimator.hpp"

#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/math/so3.hpp"

#include "sensing_test_support.hpp"

namespace softshape {
namespace {

using testing::compareMatrices;

/// A calibrated estimator for SV2 with a rotated inter-segment mount, random IMU mounts and world
/// frames, and random encoder zero offsets, plus the truth to synthesise measurements.
struct Rig {
  explicit Rig(std::uint64_t seed) : rng(seed) {
    model = buildModel(testing::sv2WithRotatedMount(rng)).value();
    data = std::make_unique<Data>(model);
    truth = testing::randomImuTruth(rng, 2);
    estimator = std::make_unique<ShapeEstimator>(model);
    // IMU calibration from the straight pose and two bends of S1.
    Matrix4X straight = testing::imuQuaternions(model, *data, VectorX::Zero(model.nq), truth);
    std::vector<BentCalibrationPose> bent;
    for (double psi : {0.0, 1.5}) {
      VectorX q = VectorX::Zero(model.nq);
      q[0] = 0.3 * std::cos(psi);
      q[1] = 0.3 * std::sin(psi);
      bent.push_back({testing::imuQuaternions(model, *data, q, truth),
                      bendingAxesForDirection(model, 0, psi)});
    }
    auto calib = calibrateImus(model, straight, bent);
    EXPECT_TRUE(calib.hasValue());
    EXPECT_TRUE(estimator->imuMap().setCalibration(*calib).isOk());
    theta0 = testing::uniformVector(rng, 4, -2.0, 2.0);
    EXPECT_TRUE(estimator->encoders().calibrate(theta0).isOk());
    encoder_truth = std::make_unique<TendonEncoderMap>(model);
    EXPECT_TRUE(encoder_truth->calibrate(theta0).isOk());
  }
  SensorMeasurement measure(const VectorX& q, double t) {
    SensorMeasurement m(model);
    m.time = t;
    m.imu_quaternions = testing::imuQuaternions(model, *data, q, truth);
    m.imu_time.setConstant(t);
    encoder_truth->motorAnglesFromConfiguration(q, m.motor_angles);
    return m;
  }
  std::mt19937_64 rng;
  Model model;
  std::unique_ptr<Data> data;
  testing::ImuTruth truth;
  std::unique_ptr<ShapeEstimator> estimator;
  std::unique_ptr<TendonEncoderMap> encoder_truth;
  VectorX theta0;
};

TEST(ShapeEstimator, RecoversConfigurationOverRandomPoses) {
  Rig rig(81);
  ASSERT_EQ(rig.model.nq, 5);
  VectorX q_est(5), qd(5);
  for (int trial = 0; trial < 500; ++trial) {
    VectorX q = testing::randomConfiguration(rig.model, rig.rng, 1.2);
    if (trial == 0) q.setZero();
    const SensorMeasurement m = rig.measure(q, 0.01 * trial);
    ASSERT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kOk) << trial;
    ASSERT_TRUE(compareMatrices(q_est, q, 1e-11)) << trial;
    const auto& diag = rig.estimator->diagnostics();
    EXPECT_EQ(diag.flags, 0u);
    EXPECT_LT(diag.max_twist, 1e-11);
    EXPECT_LT(diag.max_encoder_mismatch, 1e-11);  // tendon lengths agree with the IMUs
  }
}

TEST(ShapeEstimator, VelocityOfASmoothMotion) {
  Rig rig(82);
  VectorX q_est(5), qd(5);
  VectorX q0(5), v(5);
  q0 << 0.1, -0.05, 0.001, 0.2, 0.1;
  v << 0.2, 0.1, 0.002, -0.3, 0.05;
  EstimatorStatus s = EstimatorStatus::kOk;
  for (int k = 0; k <= 300; ++k)
    s = rig.estimator->update(rig.measure(q0 + v * (0.01 * k), 0.01 * k), q_est, qd);
  EXPECT_EQ(s, EstimatorStatus::kOk);
  EXPECT_TRUE(compareMatrices(qd, v, 1e-9));
}

TEST(ShapeEstimator, ReportsFaults) {
  Rig rig(83);
  VectorX q_est(5), qd(5);
  VectorX q(5);
  q << 0.3, 0.1, -0.002, -0.2, 0.4;
  ASSERT_EQ(rig.estimator->update(rig.measure(q, 0.0), q_est, qd), EstimatorStatus::kOk);
  VectorX q2 = q;
  q2[0] += 0.05;
  q2[3] -= 0.05;

  // Invalid quaternion on IMU 1: S2 held relative to the last valid orientation of IMU 1.
  SensorMeasurement m = rig.measure(q2, 0.01);
  m.imu_quaternions.col(1).setZero();
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kInvalidQuaternion);
  EXPECT_NEAR(q_est[0], q2[0], 1e-11);  // S1 still measured

  // Non-unit but usable quaternion: flagged, result exact.
  m = rig.measure(q2, 0.02);
  m.imu_quaternions.col(0) *= 1.2;
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kNonUnitQuaternion);
  EXPECT_TRUE(compareMatrices(q_est, q2, 1e-11));

  // Stale IMU.
  m = rig.measure(q2, 0.03);
  m.imu_time[1] = 0.03 - 0.2;
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kStaleImu);
  EXPECT_NE(rig.estimator->diagnostics().flags & kFlagStaleImu, 0u);

  // Twist of S2's IMU about its tip axis.
  m = rig.measure(q2, 0.04);
  {
    const Eigen::Vector4d c = m.imu_quaternions.col(1);
    Matrix3 Q = Quaternion(c[0], c[1], c[2], c[3]).toRotationMatrix();
    const Matrix3 M = rig.estimator->imuMap().calibration().imu_tip[1];
    Q = Q * M * math::expSO3(Vector3(0, 0, 0.3)) * M.transpose();
    const Quaternion t(Q);
    m.imu_quaternions.col(1) << t.w(), t.x(), t.y(), t.z();
  }
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kLargeTwist);
  EXPECT_GT(rig.estimator->diagnostics().max_twist, 0.25);

  // Encoders disagree with the IMU bending (a slipped tendon).
  m = rig.measure(q2, 0.05);
  m.motor_angles[0] += 10.0;
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kEncoderMismatch);

  // Non-finite encoder: δL held.
  m = rig.measure(q2, 0.06);
  const double held_dl = q_est[2];
  m.motor_angles[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kInvalidEncoder);
  EXPECT_EQ(q_est[2], held_dl);

  // Time not advancing: q̇ held.
  m = rig.measure(q2, 0.07);
  (void)rig.estimator->update(m, q_est, qd);
  const VectorX qd_before = qd;
  m = rig.measure(q, 0.07);
  EXPECT_EQ(rig.estimator->update(m, q_est, qd), EstimatorStatus::kInvalidTime);
  EXPECT_EQ(qd, qd_before);
  EXPECT_TRUE(compareMatrices(q_est, q, 1e-11));
}

TEST(ShapeEstimator, RejectsUnmeasuredElongation) {
  RobotDescription d = testing::sampleSv2WithDevices();
  d.segments[1].frozen = {false, false, false};
  auto r = ShapeEstimator::create(buildModel(d).value());
  ASSERT_FALSE(r.hasValue());
  EXPECT_NE(r.error().message.find("segments[1]"), std::string::npos);
  EstimatorOptions bad;
  bad.velocity_cutoff_hz = -1.0;
  EXPECT_FALSE(
      ShapeEstimator::create(buildModel(testing::sampleSv2WithDevices()).value(), bad).hasValue());
}

TEST(ShapeEstimator, NoHeapAllocationPerTick) {
  Rig rig(84);
  std::vector<SensorMeasurement> samples;
  for (int k = 0; k < 100; ++k)
    samples.push_back(rig.measure(testing::randomConfiguration(rig.model, rig.rng, 1.0), 0.01 * k));
  samples[50].imu_quaternions.col(0).setZero();
  VectorX q_est(5), qd(5);
  testing::AllocationCounter counter;
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  int ok = 0;
  for (const SensorMeasurement& m : samples)
    ok += rig.estimator->update(m, q_est, qd) == EstimatorStatus::kOk;
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(ok, 99);
}

}  // namespace
}  // namespace softshape
