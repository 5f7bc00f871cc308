#include "softshape/kinematics/kinematics.hpp"

#include <gtest/gtest.h>
#include <random>

#include "softshape/math/so3.hpp"

#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

using testing::compareMatrices;

Model singleSegment(double length) {
  RobotDescription d;
  SegmentDescription s = testing::tableTwoSegment(false);
  s.rest_length = length;
  d.segments.push_back(s);
  return buildModel(d).value();
}

// Golden tip frames (σ = 1) in the sign convention of docs/conventions.md.
TEST(ForwardKinematics, MatchesGoldenVectors) {
  struct Case {
    double L0;
    Vector3 q;
    Matrix3 R;
    Vector3 p;
  };
  Case cases[2];
  cases[0].L0 = 0.095;
  cases[0].q = Vector3(0.3, -0.2, 0.005);
  cases[0].R << 0.955485392397, 0.029676405069, 0.293542119462, 0.029676405069, 0.980215729954,
      -0.195694746308, -0.293542119462, 0.195694746308, 0.935701122351;
  cases[0].p = Vector3(0.014838202534, -0.009892135023, 0.097847373154);
  cases[1].L0 = 0.3;
  cases[1].q = Vector3(1.2, 0.5, -0.01);
  cases[1].R << 0.375856990071, -0.260059587471, 0.889438325000, -0.260059587471, 0.891641838554,
      0.370599302084, -0.889438325000, -0.370599302084, 0.267498828625;
  cases[1].p = Vector3(0.150834560733, 0.062847733639, 0.214947595208);
  for (const auto& c : cases) {
    const Model model = singleSegment(c.L0);
    Data data(model);
    forwardKinematics(model, data, c.q);
    EXPECT_TRUE(compareMatrices(data.segment_tip[0].linear(), c.R, 1e-11));
    EXPECT_TRUE(compareMatrices(data.segment_tip[0].translation(), c.p, 1e-11));
  }
  // tiny bend: R = I + 1e-9 skew terms, p = (L0 Δx/2, L0 Δy/2, L0)
  const Model model = singleSegment(0.3);
  Data data(model);
  forwardKinematics(model, data, Vector3(1e-9, 2e-9, 0.0));
  EXPECT_TRUE(
      compareMatrices(data.segment_tip[0].translation(), Vector3(1.5e-10, 3.0e-10, 0.3), 1e-20));
  EXPECT_NEAR(data.segment_tip[0].linear()(0, 2), 1e-9, 1e-24);
  EXPECT_NEAR(data.segment_tip[0].linear()(2, 1), -2e-9, 1e-24);
}

TEST(ForwardKinematics, StraightChainIsAlongBaseAxisWithTotalLength) {
  const Model model = buildModel(testing::sampleChain(4, 0.1)).value();
  Data data(model);
  forwardKinematics(model, data, VectorX::Zero(model.nq));
  EXPECT_TRUE(compareMatrices(data.segment_tip[3].translation(), Vector3(0, 0, 0.4), 1e-15));
  EXPECT_TRUE(compareMatrices(data.segment_tip[3].linear(), Matrix3::Identity(), 0.0));
}

TEST(ForwardKinematics, RotationIsOrthonormalEverywhere) {
  const Model model = buildModel(testing::sampleSv2()).value();
  Data data(model);
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    VectorX q = testing::uniformVector(rng, model.nq, -1.5, 1.5);
    q[2] *= 0.01;
    forwardKinematics(model, data, q);
    for (int seg = 0; seg < 2; ++seg) {
      for (double sigma : {0.0, 0.3, 0.77, 1.0}) {
        const Matrix3 R = framePose(model, data, q, seg, sigma).linear();
        EXPECT_TRUE(compareMatrices(R.transpose() * R, Matrix3::Identity(), 1e-14));
        EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
      }
    }
  }
}

// The rotation is exp of ω = σ·(−Δy, Δx, 0) (docs/conventions.md) and the position is ∫ R e_z L dσ.
TEST(ForwardKinematics, AgreesWithRodriguesAndArcIntegral) {
  const Model model = singleSegment(0.2);
  Data data(model);
  const Vector3 q(0.9, -0.4, 0.01);
  forwardKinematics(model, data, q);
  const double sigma = 0.6;
  const Isometry3 T = framePose(model, data, q, 0, sigma);
  EXPECT_TRUE(compareMatrices(T.linear(), math::expSO3(sigma * Vector3(0.4, 0.9, 0.0)), 1e-14));
  Vector3 integral = Vector3::Zero();
  const int n = 2000;  // midpoint rule, error ~ 1e-8
  for (int k = 0; k < n; ++k) {
    const double s = sigma * (k + 0.5) / n;
    integral += math::expSO3(s * Vector3(0.4, 0.9, 0.0)).col(2) * (0.21 * sigma / n);
  }
  EXPECT_TRUE(compareMatrices(T.translation(), integral, 1e-8));
}

// One segment (Δ, δL) on L equals two segments (Δ/2, δL/2) on L/2.
TEST(ForwardKinematics, SubdivisionInvariance) {
  const Model one = singleSegment(0.2);
  RobotDescription d2;
  for (int i = 0; i < 2; ++i) {
    SegmentDescription s = testing::tableTwoSegment(false);
    s.rest_length = 0.1;
    d2.segments.push_back(s);
  }
  const Model two = buildModel(d2).value();
  Data data1(one);
  Data data2(two);
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    Vector3 q = testing::uniformVector(rng, 3, -1.2, 1.2);
    q[2] *= 0.02;
    VectorX q2(6);
    q2.head<3>() = q / 2;
    q2.tail<3>() = q / 2;
    forwardKinematics(one, data1, q);
    forwardKinematics(two, data2, q2);
    EXPECT_TRUE(
        compareMatrices(data1.segment_tip[0].matrix(), data2.segment_tip[1].matrix(), 1e-14));
  }
}

TEST(ForwardKinematics, DeltaXPositiveBendsTipTowardPlusX) {
  const Model model = singleSegment(0.1);
  Data data(model);
  forwardKinematics(model, data, Vector3(0.5, 0.0, 0.0));
  EXPECT_GT(data.segment_tip[0].translation().x(), 0.0);
  forwardKinematics(model, data, Vector3(0.0, 0.5, 0.0));
  EXPECT_GT(data.segment_tip[0].translation().y(), 0.0);
}

// Frame Jacobians against central differences of the forward kinematics (linear: position;
// angular: log of the relative rotation), on random q including the straight configuration.
TEST(FrameJacobian, MatchesFiniteDifferences) {
  RobotDescription desc = testing::sampleSv2();
  desc.segments[1].mount.rotation =
      Quaternion(Eigen::AngleAxisd(0.3, Vector3(1, 2, 0).normalized()));
  const Model model = buildModel(desc).value();
  Data data(model);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    VectorX q =
        (trial == 0) ? VectorX::Zero(model.nq) : testing::uniformVector(rng, model.nq, -1.0, 1.0);
    q[2] *= 0.01;
    for (int seg = 0; seg < 2; ++seg) {
      for (double sigma : {0.25, 1.0}) {
        forwardKinematics(model, data, q);
        Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nq);
        frameJacobian(model, data, q, seg, sigma, J);
        const Isometry3 T0 = framePose(model, data, q, seg, sigma);
        Eigen::Matrix<double, 6, Eigen::Dynamic> J_fd(6, model.nq);
        const double h = 1e-6;
        for (Index k = 0; k < model.nq; ++k) {
          VectorX qp = q;
          VectorX qm = q;
          qp[k] += h;
          qm[k] -= h;
          Data dp(model);
          Data dm(model);
          forwardKinematics(model, dp, qp);
          forwardKinematics(model, dm, qm);
          const Isometry3 Tp = framePose(model, dp, qp, seg, sigma);
          const Isometry3 Tm = framePose(model, dm, qm, seg, sigma);
          J_fd.col(k).head<3>() = (Tp.translation() - Tm.translation()) / (2 * h);
          J_fd.col(k).tail<3>() = math::logSO3(Tp.linear() * Tm.linear().transpose()) / (2 * h);
        }
        EXPECT_TRUE(compareMatrices(J, J_fd, 1e-8)) << "trial " << trial << " seg " << seg;
        (void)T0;
      }
    }
  }
}

}  // namespace
}  // namespace softshape
