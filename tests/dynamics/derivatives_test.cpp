// The recursive Newton–Euler pass (rnea.hpp) and the exact derivatives built on it, checked
// against the Christoffel-form dynamics of dynamics.cpp (an independent algorithm), against complex
// steps of the pass itself, and against central differences of forwardDynamics.

#include <complex>
#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/dynamics/rnea.hpp"
#include "softshape/math/pcc_functions.hpp"

#include "dynamics_fixtures.hpp"
#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

using testing::centralDifferences;
using testing::compareMatrices;
using testing::Fixture;
using testing::randomQ;

// The shared robots plus one with a translated and rotated mount, a tip body on the first segment
// and a body on the second.
std::vector<RobotDescription> derivativeRobots() {
  std::vector<RobotDescription> list = testing::robots();
  RobotDescription offset = testing::sampleSv2();
  offset.name = "sv2-offset-mount";
  offset.segments[1].mount.translation = Vector3(0.004, -0.003, 0.01);
  offset.segments[1].mount.rotation =
      Quaternion(Eigen::AngleAxisd(-0.3, Vector3(1, 0.4, 0.2).normalized()));
  offset.rigid_bodies.push_back(
      {"plate", 0, 0.03, Vector3(0.002, 0.001, 0.004), Vector3(2e-5, 1e-5, 3e-5).asDiagonal()});
  offset.rigid_bodies.push_back(
      {"imu", 1, 0.05, Vector3(0.01, 0.0, 0.005), Vector3(1e-5, 2e-5, 2.5e-5).asDiagonal()});
  list.push_back(offset);
  return list;
}

struct State {
  VectorX q, v, a;
};

State randomState(std::mt19937_64& rng, const Model& model, double bend) {
  return {randomQ(rng, model, bend),
          testing::uniformVector(rng, model.nq, -2.0, 2.0),
          testing::uniformVector(rng, model.nq, -20.0, 20.0)};
}

// τ of the pass with coordinate k of q stepped by i·h (complex step): Im τ / h = ∂τ/∂q_k to
// rounding, with no subtraction.
MatrixX complexStepPositionDerivative(const Model& model, const State& s) {
  using Complex = std::complex<double>;
  const double h = 1e-30;
  MatrixX out(model.nq, model.nq);
  for (int k = 0; k < model.nq; ++k) {
    struct Input {
      const State& s;
      int k;
      double h;
      [[nodiscard]] Complex q(int j) const { return {s.q[j], j == k ? h : 0.0}; }
      [[nodiscard]] Complex v(int j) const { return {s.v[j], 0.0}; }
      [[nodiscard]] Complex a(int j) const { return {s.a[j], 0.0}; }
    } in{s, k, h};
    auto sink = [&](int j, const Complex& tau) { out(j, k) = tau.imag() / h; };
    rnea::inverseDynamics<Complex>(model, in, sink);
  }
  return out;
}

TEST(Rnea, EqualsChristoffelFormInverseDynamics) {
  std::mt19937_64 rng(71);
  for (const auto& d : derivativeRobots()) {
    Fixture f(d);
    Data data(f.model);
    VectorX tau(f.model.nq);
    for (int trial = 0; trial < 20; ++trial) {
      // bends up to 2 rad: both the series (σ²Δ² < 1) and the closed forms of α, β
      const State s = randomState(rng, f.model, trial < 10 ? 0.6 : 2.0);
      inverseDynamicsRecursive(f.model, s.q, s.v, s.a, tau);
      const VectorX& ref = inverseDynamics(f.model, data, s.q, s.v, s.a);
      const double scale = ref.cwiseAbs().maxCoeff();
      EXPECT_TRUE(compareMatrices(tau / scale, ref / scale, 1e-12)) << d.name;
    }
  }
}

TEST(Rnea, AccelerationAndVelocityDerivativesAreMassAndTwoCPlusD) {
  std::mt19937_64 rng(72);
  for (const auto& d : derivativeRobots()) {
    Fixture f(d);
    const int n = f.model.nq;
    Data data(f.model);
    MatrixX dq(n, n);
    MatrixX dv(n, n);
    MatrixX da(n, n);
    for (int trial = 0; trial < 10; ++trial) {
      const State s = randomState(rng, f.model, 1.5);
      inverseDynamicsDerivatives(f.model, s.q, s.v, s.a, dq, dv, da);
      computeDynamicsTerms(f.model, data, s.q, s.v, CoriolisTerms::kMatrix);
      MatrixX two_c_plus_d = 2.0 * data.C;
      two_c_plus_d.diagonal() += f.model.damping;
      EXPECT_TRUE(compareMatrices(da / data.M.norm(), data.M / data.M.norm(), 1e-13)) << d.name;
      const double scale = two_c_plus_d.cwiseAbs().maxCoeff();
      EXPECT_TRUE(compareMatrices(dv / scale, two_c_plus_d / scale, 1e-12)) << d.name;
    }
  }
}

// ∂τ/∂q against complex steps of the same pass (no subtraction: to 1e-13) and against central
// differences of the Christoffel-form inverse dynamics (the other algorithm: to the differences'
// truncation and rounding, O(1e-8) relative), at bends below and above the series switch.
TEST(Rnea, PositionDerivativeEqualsComplexStepAndCentralDifferences) {
  std::mt19937_64 rng(73);
  for (const auto& d : derivativeRobots()) {
    Fixture f(d);
    const int n = f.model.nq;
    Data data(f.model);
    MatrixX dq(n, n);
    MatrixX none(0, 0);
    for (int trial = 0; trial < 6; ++trial) {
      const State s = randomState(rng, f.model, trial < 3 ? 0.8 : 2.0);
      inverseDynamicsDerivatives(f.model, s.q, s.v, s.a, dq, none, none);
      const MatrixX ref = complexStepPositionDerivative(f.model, s);
      const double scale = ref.cwiseAbs().maxCoeff();
      EXPECT_TRUE(compareMatrices(dq / scale, ref / scale, 1e-13)) << d.name;
      const MatrixX fd = centralDifferences(s.q, 1e-6, [&](const VectorX& x) -> VectorX {
        return inverseDynamics(f.model, data, x, s.v, s.a);
      });
      EXPECT_TRUE(compareMatrices(dq / scale, fd / scale, 1e-7)) << d.name;
    }
  }
}

TEST(ForwardDynamicsJacobians, AnalyticMatchesCentralDifferences) {
  std::mt19937_64 rng(75);
  for (const auto& d : derivativeRobots()) {
    Fixture f(d);
    const int n = f.model.nq;
    Data data(f.model);
    Data work(f.model);
    MatrixX dq(n, n);
    MatrixX dv(n, n);
    MatrixX dq_fd(n, n);
    MatrixX dv_fd(n, n);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorX q = randomQ(rng, f.model, 1.2);
      const VectorX v = testing::uniformVector(rng, n, -2.0, 2.0);
      const VectorX tau = testing::uniformVector(rng, n, -0.05, 0.05);
      forwardDynamicsJacobians(f.model, data, q, v, tau, dq, dv, DerivativeMethod::kAnalytic);
      const VectorX qdd = data.qdd;
      forwardDynamicsJacobians(
          f.model, work, q, v, tau, dq_fd, dv_fd, DerivativeMethod::kCentralDifferences);
      const double scale = dq_fd.cwiseAbs().maxCoeff();
      EXPECT_TRUE(compareMatrices(dq / scale, dq_fd / scale, 1e-7)) << d.name;
      EXPECT_TRUE(compareMatrices(dv, dv_fd, 0.0)) << d.name;
      // data is left at (q, v): q̈ as forwardDynamics gives it
      const VectorX ref = forwardDynamics(f.model, work, q, v, tau);
      EXPECT_TRUE(compareMatrices(qdd, ref, 1e-9 * ref.cwiseAbs().maxCoeff())) << d.name;
    }
  }
}

// At Δ = 0 the Δ-parameterisation has no singularity: the derivatives there are finite and a
// 1e-9 rad bend changes them by O(1e-9); across σ²Δ² = 1 (series → closed forms) they are
// continuous.
TEST(Rnea, DerivativesContinuousAtStraightConfigurationAndAcrossSeriesSwitch) {
  Fixture f(testing::sampleSv2());
  const int n = f.model.nq;
  MatrixX a_dq(n, n);
  MatrixX b_dq(n, n);
  MatrixX a_dv(n, n);
  MatrixX b_dv(n, n);
  MatrixX none(0, 0);
  const VectorX v = VectorX::Constant(n, 0.5);
  const VectorX acc = VectorX::Constant(n, 3.0);
  VectorX q0 = VectorX::Zero(n);
  VectorX q1 = q0;
  q1[0] = 1e-9;
  q1[3] = -2e-9;
  inverseDynamicsDerivatives(f.model, q0, v, acc, a_dq, a_dv, none);
  inverseDynamicsDerivatives(f.model, q1, v, acc, b_dq, b_dv, none);
  EXPECT_TRUE(a_dq.allFinite() && a_dv.allFinite());
  EXPECT_TRUE(compareMatrices(a_dq, b_dq, 1e-7 * a_dq.cwiseAbs().maxCoeff()));
  EXPECT_TRUE(compareMatrices(a_dv, b_dv, 1e-7 * a_dv.cwiseAbs().maxCoeff()));
  // the tip node (σ = 1) switches at Δ = 1
  const Vector3 dir(0.6, 0.8, 0.0);
  VectorX qa = q0;
  VectorX qb = q0;
  qa.head<2>() = (math::kSecondDerivativeSeriesThreshold * (1 - 1e-12)) * dir.head<2>();
  qb.head<2>() = (math::kSecondDerivativeSeriesThreshold * (1 + 1e-12)) * dir.head<2>();
  inverseDynamicsDerivatives(f.model, qa, v, acc, a_dq, none, none);
  inverseDynamicsDerivatives(f.model, qb, v, acc, b_dq, none, none);
  EXPECT_TRUE(compareMatrices(a_dq, b_dq, 1e-9 * a_dq.cwiseAbs().maxCoeff()));
}

// An upright straight segment at rest under gravity: ∂τ/∂Δx = ∂G_Δx/∂Δx + K = −m g L/12 + K
// (the closed form of Gravity.StraightSegmentGravityStiffnessIsMinusMgLOver12, here exact).
TEST(Rnea, StraightUprightSegmentGravityStiffness) {
  RobotDescription d;
  d.segments.push_back(testing::tableTwoSegment(true));  // S2 alone: 0.639 kg, 0.3 m
  d.gravity = Vector3(0, 0, -9.81);
  Fixture f(d);
  const int n = f.model.nq;
  MatrixX dq(n, n);
  MatrixX none(0, 0);
  const VectorX zero = VectorX::Zero(n);
  inverseDynamicsDerivatives(f.model, zero, zero, zero, dq, none, none);
  const double expected = -0.639 * 9.81 * 0.3 / 12.0;
  EXPECT_NEAR(dq(0, 0) - f.model.stiffness[0], expected, 1e-12);
  EXPECT_NEAR(dq(1, 1) - f.model.stiffness[1], expected, 1e-12);
  EXPECT_NEAR(dq(0, 1), 0.0, 1e-15);
}

// A corrupt state (NaN, as a diverged integration leaves) gives non-finite Jacobians, not garbage
// that looks finite, and the next good state gives the right ones again.
TEST(ForwardDynamicsJacobians, CorruptStateIsNotFinite) {
  Fixture f(testing::sampleSv2());
  const int n = f.model.nq;
  Data data(f.model);
  Data work(f.model);
  MatrixX dq(n, n);
  MatrixX dv(n, n);
  MatrixX dq_fd(n, n);
  MatrixX dv_fd(n, n);
  const VectorX v = VectorX::Constant(n, 0.1);
  const VectorX tau = VectorX::Zero(n);
  VectorX q = VectorX::Zero(n);
  q[0] = std::numeric_limits<double>::quiet_NaN();
  forwardDynamicsJacobians(f.model, data, q, v, tau, dq, dv);
  EXPECT_FALSE(dq.allFinite());
  EXPECT_FALSE(dv.allFinite());
  EXPECT_FALSE(data.qdd.allFinite());
  q[0] = 0.1;
  forwardDynamicsJacobians(f.model, data, q, v, tau, dq, dv);
  forwardDynamicsJacobians(
      f.model, work, q, v, tau, dq_fd, dv_fd, DerivativeMethod::kCentralDifferences);
  ASSERT_TRUE(dq.allFinite());
  EXPECT_TRUE(compareMatrices(dq, dq_fd, 1e-7 * dq_fd.cwiseAbs().maxCoeff()));
}

// The pass recurses once a segment (≈ 5 kB of stack each with dual numbers): a 100-segment chain
// (nq = 300) runs, and its derivative columns at the base, the middle and the tip agree with
// central differences of the Christoffel form.
TEST(Rnea, LongChainDerivatives) {
  Fixture f(testing::sampleChain(100));
  const int n = f.model.nq;
  std::mt19937_64 rng(76);
  const State s = randomState(rng, f.model, 0.1);
  MatrixX dq(n, n);
  MatrixX none(0, 0);
  inverseDynamicsDerivatives(f.model, s.q, s.v, s.a, dq, none, none);
  Data data(f.model);
  const std::vector<int> columns = {0, n / 2, n - 1};
  const MatrixX fd = centralDifferences(
      s.q,
      1e-6,
      [&](const VectorX& x) -> VectorX { return inverseDynamics(f.model, data, x, s.v, s.a); },
      columns);
  for (const int k : columns) {
    const double scale = fd.col(k).cwiseAbs().maxCoeff();
    EXPECT_TRUE(compareMatrices(dq.col(k) / scale, fd.col(k) / scale, 1e-6)) << "column " << k;
  }
}

TEST(Rnea, DerivativesDoNotAllocate) {
  Fixture f(testing::sampleSv2());
  const int n = f.model.nq;
  Data data(f.model);
  MatrixX dq(n, n);
  MatrixX dv(n, n);
  MatrixX da(n, n);
  const VectorX q = VectorX::Constant(n, 0.2);
  const VectorX v = VectorX::Constant(n, 0.3);
  const VectorX tau = VectorX::Constant(n, 0.1);
  forwardDynamicsJacobians(f.model, data, q, v, tau, dq, dv);  // warm-up
  const testing::AllocationCounter counter;
  for (int i = 0; i < 5; ++i) {
    forwardDynamicsJacobians(f.model, data, q, v, tau, dq, dv);
    inverseDynamicsDerivatives(f.model, q, v, tau, dq, dv, da);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace softshape
