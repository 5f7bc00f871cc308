#include "softshape/sensing/imu.hpp"

#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/so3.hpp"

#include "sensing_test_support.hpp"

namespace softshape {
namespace {

using testing::compareMatrices;

TEST(Quaternion, NormalisesAndConverts) {
  Matrix3 R;
  const double h = std::sqrt(0.5);
  EXPECT_EQ(quaternionToRotation(Eigen::Vector4d(h, 0, 0, h), R), QuaternionStatus::kOk);
  Matrix3 expected;
  expected << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // 90° about z
  EXPECT_TRUE(compareMatrices(R, expected, 1e-15));
  // BNO055 int16 scaled by 1/16384, slightly off unit norm: still the same rotation.
  EXPECT_EQ(quaternionToRotation(Eigen::Vector4d(11585, 0, 0, 11585) / 16384.0, R),
            QuaternionStatus::kOk);
  EXPECT_TRUE(compareMatrices(R, expected, 1e-12));
  EXPECT_EQ(quaternionToRotation(Eigen::Vector4d(1.2 * h, 0, 0, 1.2 * h), R),
            QuaternionStatus::kNotUnit);
  EXPECT_TRUE(compareMatrices(R, expected, 1e-15));
  const Matrix3 before = R;
  EXPECT_EQ(quaternionToRotation(Eigen::Vector4d(0, 0, 0, 0), R), QuaternionStatus::kInvalid);
  EXPECT_EQ(
      quaternionToRotation(Eigen::Vector4d(std::numeric_limits<double>::quiet_NaN(), 0, 0, 1), R),
      QuaternionStatus::kInvalid);
  EXPECT_TRUE(compareMatrices(R, before, 0.0));
}

Model singleSegment() {
  RobotDescription d;
  d.segments.push_back(testing::tableTwoSegment(false));
  return buildModel(d).value();
}

TEST(Bending, LogMapRoundTripOverRandomConfigurations) {
  const Model model = singleSegment();
  Data data(model);
  std::mt19937_64 rng(51);
  std::vector<Vector3> cases = {Vector3::Zero(),
                                Vector3(1e-9, 0, 0),
                                Vector3(0, 1e-9, 0),
                                Vector3(1e-9, -2e-9, 0.001),
                                Vector3(0.3, -0.2, 0.005)};
  for (int i = 0; i < 2000; ++i)
    cases.push_back(testing::uniformVector(rng, 3, -2.0, 2.0).cwiseProduct(Vector3(1, 1, 0.005)));
  for (const Vector3& q : cases) {
    if (std::hypot(q.x(), q.y()) > 3.0) continue;
    forwardKinematics(model, data, q);
    const Matrix3 R = data.segment_tip[0].linear();
    const SegmentBending b = bendingFromRotation(R);
    const double tol = 2e-15 * std::max(1.0, std::hypot(q.x(), q.y()));
    ASSERT_NEAR(b.dx, q.x(), tol) << q.transpose();
    ASSERT_NEAR(b.dy, q.y(), tol) << q.transpose();
    ASSERT_NEAR(b.twist, 0.0, 1e-15);
    const SegmentBending c = bendingFromRotationAtan2(R);
    ASSERT_NEAR(c.dx, q.x(), 4 * tol) << q.transpose();
    ASSERT_NEAR(c.dy, q.y(), 4 * tol) << q.transpose();
    ASSERT_NEAR(c.twist, 0.0, 1e-14);
    if (q.head<2>().norm() > 0 && q.head<2>().norm() < 1e-8) {
      // Relative accuracy at tiny Δ: no cancellation.
      if (q.x() != 0.0) {
        ASSERT_NEAR(b.dx / q.x(), 1.0, 1e-12);
      }
      if (q.y() != 0.0) {
        ASSERT_NEAR(b.dy / q.y(), 1.0, 1e-12);
      }
    }
  }
}

TEST(Bending, TwistIsReportedAsDiagnostic) {
  const Model model = singleSegment();
  Data data(model);
  forwardKinematics(model, data, Vector3(0.2, 0.1, 0.0));
  const Matrix3 R = data.segment_tip[0].linear() * math::expSO3(Vector3(0, 0, 0.15));
  EXPECT_GT(std::abs(bendingFromRotation(R).twist), 0.13);
  EXPECT_GT(std::abs(bendingFromRotationAtan2(R).twist), 0.13);
}

TEST(ImuMap, RoundTripWithRotatedMountsAndWorldFrames) {
  std::mt19937_64 rng(52);
  const Model model = buildModel(testing::sv2WithRotatedMount(rng)).value();
  Data data(model);
  const testing::ImuTruth truth = testing::randomImuTruth(rng, 2);
  ImuMap map(model);
  ASSERT_TRUE(map.setCalibration(testing::trueCalibration(model, truth)).isOk());
  EXPECT_EQ(map.imuOfSegment(0), 0);
  EXPECT_EQ(map.imuOfSegment(1), 1);
  std::vector<Matrix3> Q(2), R(2);
  for (int trial = 0; trial < 1000; ++trial) {
    VectorX q = testing::randomConfiguration(model, rng, 1.5);
    if (trial == 0) q.setZero();
    if (trial == 1) q << 1e-9, -1e-9, 0.0, 2e-9, 1e-9;
    const Matrix4X quats = testing::imuQuaternions(model, data, q, truth);
    for (int k = 0; k < 2; ++k)
      ASSERT_EQ(quaternionToRotation(quats.col(k), Q[static_cast<std::size_t>(k)]),
                QuaternionStatus::kOk);
    map.segmentRotations(Q, R);
    const SegmentBending b1 = bendingFromRotation(R[0]);
    const SegmentBending b2 = bendingFromRotation(R[1]);
    ASSERT_NEAR(b1.dx, q[0], 1e-12) << trial;
    ASSERT_NEAR(b1.dy, q[1], 1e-12) << trial;
    ASSERT_NEAR(b2.dx, q[3], 1e-12) << trial;
    ASSERT_NEAR(b2.dy, q[4], 1e-12) << trial;
    ASSERT_NEAR(b2.twist, 0.0, 1e-12);
  }
  // Ignoring the known mount rotation T between the segments breaks the second segment.
  RobotDescription no_mount = model.description;
  no_mount.segments[1].mount.rotation = Quaternion::Identity();
  ImuMap wrong(buildModel(no_mount).value());
  ASSERT_TRUE(wrong.setCalibration(testing::trueCalibration(model, truth)).isOk());
  const VectorX q0 = VectorX::Zero(model.nq);
  const Matrix4X quats = testing::imuQuaternions(model, data, q0, truth);
  for (int k = 0; k < 2; ++k)
    (void)quaternionToRotation(quats.col(k), Q[static_cast<std::size_t>(k)]);
  wrong.segmentRotations(Q, R);
  EXPECT_GT(math::logSO3(R[1]).norm(), 0.01);
}

TEST(ImuMap, RejectsMissingImuAndBadCalibration) {
  RobotDescription d = testing::sampleSv2WithDevices();
  d.imus.pop_back();
  auto r = ImuMap::create(buildModel(d).value());
  ASSERT_FALSE(r.hasValue());
  EXPECT_NE(r.error().message.find("no IMU"), std::string::npos);
  d = testing::sampleSv2WithDevices();
  d.imus[1].segment = 0;
  EXPECT_FALSE(ImuMap::create(buildModel(d).value()).hasValue());
  ImuMap map(buildModel(testing::sampleSv2WithDevices()).value());
  ImuCalibration c = map.calibration();
  c.imu_tip[1] *= 2.0;
  EXPECT_FALSE(map.setCalibration(c).isOk());
  c.imu_tip.pop_back();
  EXPECT_FALSE(map.setCalibration(c).isOk());
}

/// Straight pose and bends of S1 toward ψ and ψ + 90° (S2 straight).
struct CalibrationData {
  Matrix4X straight;
  std::vector<BentCalibrationPose> bent;
};

CalibrationData calibrationData(const Model& model,
                                const testing::ImuTruth& truth,
                                std::vector<double> directions,
                                double angle) {
  Data data(model);
  CalibrationData c;
  c.straight = testing::imuQuaternions(model, data, VectorX::Zero(model.nq), truth);
  for (double psi : directions) {
    VectorX q = VectorX::Zero(model.nq);
    q[0] = angle * std::cos(psi);
    q[1] = angle * std::sin(psi);
    c.bent.push_back(
        {testing::imuQuaternions(model, data, q, truth), bendingAxesForDirection(model, 0, psi)});
  }
  return c;
}

TEST(ImuCalibration, RecoversRandomMountsAndWorldAlignment) {
  for (std::uint64_t seed : {61u, 62u, 63u}) {
    std::mt19937_64 rng(seed);
    const Model model = buildModel(testing::sv2WithRotatedMount(rng)).value();
    const testing::ImuTruth truth = testing::randomImuTruth(rng, 2);
    const CalibrationData data = calibrationData(model, truth, {0.4, 0.4 + 1.3}, 0.35);
    auto calib = calibrateImus(model, data.straight, data.bent);
    ASSERT_TRUE(calib.hasValue()) << calib.error().message;
    const ImuCalibration expected = testing::trueCalibration(model, truth);
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_TRUE(compareMatrices(calib->imu_tip[k], expected.imu_tip[k], 1e-12)) << seed;
      EXPECT_TRUE(compareMatrices(calib->world_base[k], expected.world_base[k], 1e-12)) << seed;
    }
  }
}

TEST(ImuCalibration, OneBendSufficesWithImuZAlongBackbone) {
  std::mt19937_64 rng(64);
  const Model model = buildModel(testing::sv2WithRotatedMount(rng)).value();
  testing::ImuTruth truth = testing::randomImuTruth(rng, 2);
  truth.tip_imu[0] = math::expSO3(Vector3(0, 0, 2.1));  // pure yaw mounts
  truth.tip_imu[1] = math::expSO3(Vector3(0, 0, -0.7));
  const CalibrationData data = calibrationData(model, truth, {1.0}, 0.3);
  EXPECT_FALSE(calibrateImus(model, data.straight, data.bent).hasValue());
  ImuCalibrationOptions opts;
  opts.imu_z_along_backbone = true;
  auto calib = calibrateImus(model, data.straight, data.bent, opts);
  ASSERT_TRUE(calib.hasValue()) << calib.error().message;
  const ImuCalibration expected = testing::trueCalibration(model, truth);
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_TRUE(compareMatrices(calib->imu_tip[k], expected.imu_tip[k], 1e-12));
}

TEST(ImuCalibration, ParallelBendsAreRejected) {
  std::mt19937_64 rng(65);
  const Model model = buildModel(testing::sv2WithRotatedMount(rng)).value();
  const testing::ImuTruth truth = testing::randomImuTruth(rng, 2);
  const CalibrationData data = calibrationData(model, truth, {0.5, 0.5}, 0.3);
  auto calib = calibrateImus(model, data.straight, data.bent);
  ASSERT_FALSE(calib.hasValue());
  EXPECT_NE(calib.error().message.find("imus[0]"), std::string::npos);
}

}  // namespace
}  // namespace softshape
