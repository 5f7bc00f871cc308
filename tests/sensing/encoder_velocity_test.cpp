#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/sensing/encoders.hpp"
#include "softshape/sensing/velocity_filter.hpp"

#include "sensing_test_support.hpp"

namespace softshape {
namespace {

TEST(TendonEncoders, LengthsRoundTripAndElongationIsMeanLength) {
  RobotDescription d = testing::sampleSv2WithDevices();
  d.motors[2].direction = -1;
  d.motors[3].spool_radius = 0.012;
  const Model model = buildModel(d).value();
  TendonEncoderMap enc(model);
  std::mt19937_64 rng(71);
  const VectorX theta0 = testing::uniformVector(rng, 4, -3.0, 3.0);
  ASSERT_TRUE(enc.calibrate(theta0).isOk());
  EXPECT_TRUE(enc.segmentMeasured(0));
  EXPECT_FALSE(enc.segmentMeasured(1));
  VectorX lengths(4), exact(4), angles(4);
  // At the calibration pose every tendon has its rest length.
  enc.tendonLengths(theta0, lengths);
  EXPECT_TRUE(testing::compareMatrices(lengths, VectorX::Constant(4, 0.095), 1e-15));
  for (int trial = 0; trial < 1000; ++trial) {
    const VectorX q = testing::randomConfiguration(model, rng, 1.2);
    enc.motorAnglesFromConfiguration(q, angles);
    enc.tendonLengths(angles, lengths);
    enc.lengthsFromConfiguration(q, exact);
    ASSERT_TRUE(testing::compareMatrices(lengths, exact, 1e-15));
    // ℓ_j = L0 + δL − d·Δ directly from the layout.
    for (int j = 0; j < 4; ++j) {
      const auto& off = d.tendons[static_cast<std::size_t>(j)].offset;
      ASSERT_NEAR(exact[j], 0.095 + q[2] - off.x() * q[0] - off.y() * q[1], 1e-16);
    }
    const Vector3 s1 = enc.segmentFromLengths(0, lengths);
    ASSERT_NEAR(s1.x(), q[0], 1e-12);
    ASSERT_NEAR(s1.y(), q[1], 1e-12);
    ASSERT_NEAR(s1.z(), q[2], 1e-15);
    ASSERT_NEAR(s1.z(), lengths.mean() - 0.095, 1e-15);
  }
  // Winding motor 0 (positive angle, direction +1) shortens its tendon by r·θ.
  VectorX wound = theta0;
  wound[0] += 0.5;
  enc.tendonLengths(wound, lengths);
  EXPECT_NEAR(lengths[0], 0.095 - 0.01 * 0.5, 1e-15);
  wound = theta0;
  wound[2] += 0.5;  // direction −1: the same angle pays out
  enc.tendonLengths(wound, lengths);
  EXPECT_NEAR(lengths[2], 0.095 + 0.01 * 0.5, 1e-15);
}

TEST(TendonEncoders, LeastSquaresForAsymmetricLayouts) {
  // Three tendons not centred (Σd ≠ 0): δL is no longer the mean, the least squares still exact.
  const Model model =
      buildModel(testing::segmentWithTendons({{0.02, 0.0}, {0.0, 0.015}, {-0.01, -0.01}}, 0.5))
          .value();
  TendonEncoderMap enc(model);
  std::mt19937_64 rng(72);
  VectorX lengths(3);
  for (int trial = 0; trial < 200; ++trial) {
    const VectorX q = testing::randomConfiguration(model, rng, 1.0);
    enc.lengthsFromConfiguration(q, lengths);
    ASSERT_TRUE(testing::compareMatrices(enc.segmentFromLengths(0, lengths), q, 1e-12));
  }
  // Calibration at a bent reference pose.
  const Vector3 q_ref(0.2, -0.1, 0.001);
  const VectorX theta_ref = testing::uniformVector(rng, 3, -1.0, 1.0);
  ASSERT_TRUE(enc.calibrate(theta_ref, q_ref).isOk());
  enc.tendonLengths(theta_ref, lengths);
  EXPECT_TRUE(testing::compareMatrices(enc.segmentFromLengths(0, lengths), q_ref, 1e-13));
  EXPECT_FALSE(enc.calibrate(VectorX::Zero(2)).isOk());
}

TEST(TendonEncoders, RejectsMissingMotor) {
  RobotDescription d = testing::sampleSv2();
  d.motors.clear();  // tendons without motors: a valid model that no encoder can measure
  for (auto& t : d.tendons) t.motor = -1;
  auto r = TendonEncoderMap::create(buildModel(d).value());
  ASSERT_FALSE(r.hasValue());
  EXPECT_NE(r.error().message.find("tendons[0].motor"), std::string::npos);
}

TEST(VelocityFilter, UnitDcGainOnConstantVelocity) {
  auto filter = VelocityFilter::create(2, 10.0, 0.01);
  ASSERT_TRUE(filter.hasValue());
  const Eigen::Vector2d v(0.3, -2.0);
  VectorX est(2);
  EXPECT_EQ(filter->update(Eigen::Vector2d(1.0, 2.0), 0.0, est), VelocityStatus::kInitialising);
  EXPECT_EQ(est, VectorX::Zero(2));
  for (int k = 1; k <= 400; ++k) {
    const double t = 0.01 * k;
    ASSERT_EQ(filter->update(Eigen::Vector2d(1.0, 2.0) + v * t, 0.01, est), VelocityStatus::kOk);
  }
  EXPECT_TRUE(testing::compareMatrices(est, v, 1e-12));
  // Standing still: decays to zero.
  const VectorX hold = Eigen::Vector2d(1.0, 2.0) + v * 4.0;
  for (int k = 0; k < 400; ++k) (void)filter->update(hold, 0.01, est);
  EXPECT_LT(est.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(VelocityFilter, DelayOnAVelocityRampMatchesPrediction) {
  for (double cutoff : {2.0, 10.0, 30.0}) {
    auto filter = VelocityFilter::create(1, cutoff, 0.01);
    ASSERT_TRUE(filter.hasValue());
    const double a = 1.7;  // q = ½ a t², q̇ = a t
    VectorX est(1);
    VectorX q(1);
    double t = 0.0;
    for (int k = 0; k <= 1000; ++k) {
      t = 0.01 * k;
      q[0] = 0.5 * a * t * t;
      (void)filter->update(q, 0.01, est);
    }
    const double measured_delay = t - est[0] / a;
    EXPECT_NEAR(measured_delay, filter->delay(), 1e-9) << cutoff;
    // The delay falls with the cutoff: 1/(2π f_c) + half a sample for dt ≪ 1/f_c.
    if (cutoff == 2.0) {
      EXPECT_NEAR(filter->delay(), 1.0 / (2 * 3.14159265 * 2.0) + 0.005, 5e-3);
    }
  }
}

TEST(VelocityFilter, ButterworthDcGainAndRampDelay) {
  for (double cutoff : {3.0, 15.0, 40.0}) {
    auto filter = VelocityFilter::create(1, cutoff, 0.01, VelocityFilterKind::kButterworth2);
    ASSERT_TRUE(filter.hasValue());
    VectorX est(1), q(1);
    // Constant velocity: unit DC gain.
    for (int k = 0; k <= 1000; ++k) {
      q[0] = 0.7 * 0.01 * k;
      (void)filter->update(q, 0.01, est);
    }
    EXPECT_NEAR(est[0], 0.7, 1e-12) << cutoff;
    filter->reset();
    const double a = -0.9;
    double t = 0.0;
    for (int k = 0; k <= 1000; ++k) {
      t = 0.01 * k;
      q[0] = 0.5 * a * t * t;
      (void)filter->update(q, 0.01, est);
    }
    EXPECT_NEAR(t - est[0] / a, filter->delay(), 1e-9) << cutoff;
    // Continuous Butterworth: √2/ω_c at DC (plus half a sample), close for f_c ≪ 1/dt.
    if (cutoff == 3.0) {
      EXPECT_NEAR(filter->delay(), std::sqrt(2.0) / (2 * 3.14159265 * 3.0) + 0.005, 2e-3);
    }
  }
  // Attenuation above the cutoff: sharper than the first-order filter at 4 f_c.
  auto first = VelocityFilter::create(1, 5.0, 0.001);
  auto second = VelocityFilter::create(1, 5.0, 0.001, VelocityFilterKind::kButterworth2);
  double peak1 = 0.0, peak2 = 0.0;
  VectorX e1(1), e2(1), q(1);
  for (int k = 0; k <= 4000; ++k) {
    const double t = 0.001 * k;
    q[0] = std::sin(2 * 3.14159265358979 * 20.0 * t) / (2 * 3.14159265358979 * 20.0);
    (void)first->update(q, 0.001, e1);
    (void)second->update(q, 0.001, e2);
    if (k > 2000) {
      peak1 = std::max(peak1, std::abs(e1[0]));
      peak2 = std::max(peak2, std::abs(e2[0]));
    }
  }
  EXPECT_NEAR(peak1, 1.0 / std::sqrt(1.0 + 16.0), 0.02);   // |H(4 f_c)| first order
  EXPECT_NEAR(peak2, 1.0 / std::sqrt(1.0 + 256.0), 0.01);  // |H(4 f_c)| Butterworth
  EXPECT_FALSE(VelocityFilter::create(1, 60.0, 0.01, VelocityFilterKind::kButterworth2).hasValue());
}

TEST(VelocityFilter, InvalidSamplesKeepTheEstimate) {
  auto filter = VelocityFilter::create(1, 10.0, 0.01);
  VectorX est(1);
  VectorX q(1);
  for (int k = 0; k < 50; ++k) {
    q[0] = 0.1 * k * 0.01;
    (void)filter->update(q, 0.01, est);
  }
  const double before = est[0];
  EXPECT_EQ(filter->update(q, 0.0, est), VelocityStatus::kInvalidTimeStep);
  EXPECT_EQ(est[0], before);
  q[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(filter->update(q, 0.01, est), VelocityStatus::kInvalidSample);
  EXPECT_EQ(est[0], before);
  EXPECT_FALSE(VelocityFilter::create(1, 0.0, 0.01).hasValue());
  EXPECT_FALSE(VelocityFilter::create(0, 1.0, 0.01).hasValue());
  EXPECT_FALSE(VelocityFilter::create(1, 1.0, -1.0).hasValue());
}

}  // namespace
}  // namespace softshape
