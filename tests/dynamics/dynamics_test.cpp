#include "softshape/dynamics/dynamics.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/math/pcc_functions.hpp"

#include "dynamics_fixtures.hpp"
#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

using testing::compareMatrices;
using testing::Fixture;
using testing::massMatrix;
using testing::randomQ;
using testing::robots;

TEST(MassMatrix, IsSymmetricPositiveDefiniteOnRandomConfigurations) {
  std::mt19937_64 rng(1);
  for (const auto& d : robots()) {
    Fixture f(d);
    for (int trial = 0; trial < 50; ++trial) {
      const MatrixX M = massMatrix(f.model, randomQ(rng, f.model, 1.5));
      EXPECT_TRUE(compareMatrices(M, M.transpose(), 0.0));
      Eigen::SelfAdjointEigenSolver<MatrixX> eig(M);
      EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    }
  }
}

// C is built from the Christoffel symbols of M: compare with Γ_ijk from central differences of M.
TEST(Coriolis, EqualsChristoffelSymbolsOfFiniteDifferenceMassMatrix) {
  std::mt19937_64 rng(2);
  for (const auto& d : robots()) {
    Fixture f(d);
    const int n = f.model.nq;
    for (int trial = 0; trial < 5; ++trial) {
      const VectorX q = randomQ(rng, f.model);
      const VectorX v = testing::uniformVector(rng, n, -2.0, 2.0);
      std::vector<MatrixX> dM(static_cast<std::size_t>(n));
      const double h = 1e-6;
      for (int k = 0; k < n; ++k) {
        VectorX qp = q;
        VectorX qm = q;
        qp[k] += h;
        qm[k] -= h;
        dM[static_cast<std::size_t>(k)] =
            (massMatrix(f.model, qp) - massMatrix(f.model, qm)) / (2 * h);
      }
      MatrixX C_ref = MatrixX::Zero(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) {
            const auto uk = static_cast<std::size_t>(k);
            const auto uj = static_cast<std::size_t>(j);
            const auto ui = static_cast<std::size_t>(i);
            C_ref(i, j) += 0.5 * (dM[uk](i, j) + dM[uj](i, k) - dM[ui](j, k)) * v[k];
          }
      Data data(f.model);
      computeDynamicsTerms(f.model, data, q, v);
      const double scale = std::max(1e-6, C_ref.cwiseAbs().maxCoeff());
      EXPECT_TRUE(compareMatrices(data.C / scale, C_ref / scale, 1e-7)) << d.name;
    }
  }
}

TEST(Coriolis, MdotMinusTwoCIsSkewSymmetric) {
  std::mt19937_64 rng(3);
  for (const auto& d : robots()) {
    Fixture f(d);
    for (int trial = 0; trial < 10; ++trial) {
      const VectorX q = randomQ(rng, f.model);
      const VectorX v = testing::uniformVector(rng, f.model.nq, -2.0, 2.0);
      const double h = 1e-6;
      const MatrixX Mdot =
          (massMatrix(f.model, q + h * v) - massMatrix(f.model, q - h * v)) / (2 * h);
      Data data(f.model);
      computeDynamicsTerms(f.model, data, q, v);
      const MatrixX S = Mdot - 2.0 * data.C;
      const double scale = std::max(1e-6, Mdot.cwiseAbs().maxCoeff());
      EXPECT_TRUE(compareMatrices(S / scale, -S.transpose() / scale, 1e-7)) << d.name;
    }
  }
}

// The bias-acceleration (recursive Newton–Euler) C q̇ of forwardDynamics equals the Christoffel
// matrix times q̇, and M, G do not depend on which is computed; at q = 0 and on random states,
// with mounts and rigid bodies.
TEST(Coriolis, ProductEqualsMatrixTimesVelocity) {
  std::mt19937_64 rng(7);
  std::vector<RobotDescription> cases = robots();
  for (const int points : {3, 12, 17}) {  // padded lanes, two and three chunks of Gauss points
    RobotDescription d = testing::sampleSv2();
    d.quadrature_points = points;
    d.name += "-" + std::to_string(points) + "-points";
    cases.push_back(d);
  }
  for (const auto& d : cases) {
    Fixture f(d);
    Data full(f.model);
    Data product(f.model);
    for (int trial = 0; trial < 20; ++trial) {
      // q = 0, then every bend range of the series truncation (Δ < 0.1, < 0.5, < 1), then random
      const double bends[] = {0.0, 0.05, 0.3, 0.9};
      const VectorX q = trial < 4
                            ? VectorX(randomQ(rng, f.model, 1.0).normalized() * bends[trial] * 0.99)
                            : randomQ(rng, f.model, 1.5);
      const VectorX v = testing::uniformVector(rng, f.model.nq, -3.0, 3.0);
      computeDynamicsTerms(f.model, full, q, v, CoriolisTerms::kMatrix);
      computeDynamicsTerms(f.model, product, q, v, CoriolisTerms::kProduct);
      const double scale = std::max(1e-12, full.Cv.cwiseAbs().maxCoeff());
      EXPECT_TRUE(compareMatrices(product.Cv / scale, full.Cv / scale, 1e-11))
          << d.name << " trial " << trial << "\n"
          << product.Cv.transpose() << "\n"
          << full.Cv.transpose();
      EXPECT_TRUE(compareMatrices(product.M, full.M, 1e-14)) << d.name;
      EXPECT_TRUE(compareMatrices(product.G, full.G, 1e-14)) << d.name;
      EXPECT_NEAR(product.kinetic_energy, full.kinetic_energy, 1e-14);
      EXPECT_NEAR(product.gravity_energy, full.gravity_energy, 1e-14);
    }
  }
}

// ∂q̈/∂q̇ = −M⁻¹(2C + D) against central differences of forwardDynamics in q̇.
TEST(Dynamics, VelocityJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(11);
  for (const auto& d : robots()) {
    Fixture f(d);
    const int n = f.model.nq;
    Data data(f.model);
    Data work(f.model);
    MatrixX J(n, n);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorX q = randomQ(rng, f.model, 1.2);
      const VectorX v = testing::uniformVector(rng, n, -2.0, 2.0);
      const VectorX tau = testing::uniformVector(rng, n, -0.05, 0.05);
      velocityJacobian(f.model, data, q, v, J);
      const MatrixX fd = testing::centralDifferences(v, 1e-6, [&](const VectorX& x) -> VectorX {
        return forwardDynamics(f.model, work, q, x, tau);
      });
      const double scale = fd.cwiseAbs().maxCoeff();
      EXPECT_TRUE(compareMatrices(J / scale, fd / scale, 1e-7)) << d.name;
    }
  }
}

TEST(Gravity, IsGradientOfGravityPotential) {
  std::mt19937_64 rng(4);
  for (const auto& d : robots()) {
    Fixture f(d);
    Data data(f.model);
    for (int trial = 0; trial < 10; ++trial) {
      const VectorX q = randomQ(rng, f.model);
      const auto potential = [&](const VectorX& x) {
        Data w(f.model);
        computeDynamicsTerms(f.model, w, x, VectorX::Zero(f.model.nq));
        return VectorX::Constant(1, w.gravity_energy);
      };
      const MatrixX dU = testing::finiteDifferenceJacobian(potential, q, 1e-6);
      computeDynamicsTerms(f.model, data, q, VectorX::Zero(f.model.nq));
      EXPECT_TRUE(compareMatrices(data.G.transpose(), dU, 1e-8)) << d.name;
      // the gravity-only path agrees with the full pass
      const VectorX G_full = data.G;
      EXPECT_TRUE(compareMatrices(computeGravity(f.model, data, q), G_full, 1e-14));
    }
  }
}

// Closed forms of a single segment: CoM p = L(Δx γ, Δy γ, α) (docs/model.md §4).
TEST(Gravity, SingleSegmentPotentialMatchesCentreOfMassClosedForm) {
  RobotDescription d;
  d.segments.push_back(testing::tableTwoSegment(false));
  d.gravity = Vector3(-3.0, 2.0, -9.81);
  Fixture f(d);
  Data data(f.model);
  const Vector3 q(0.7, -0.3, 0.004);
  computeDynamicsTerms(f.model, data, q, Vector3::Zero());
  const double u = q[0] * q[0] + q[1] * q[1];
  const double L = 0.095 + q[2];
  const Vector3 com =
      L * Vector3(q[0] * math::gamma(u).value, q[1] * math::gamma(u).value, math::alpha(u).value);
  EXPECT_NEAR(data.gravity_energy, -0.340 * d.gravity.dot(com), 1e-15);
}

// ∂²U_g/∂Δx² at the straight configuration is −m g L/12 (docs/model.md §4).
TEST(Gravity, StraightSegmentGravityStiffnessIsMinusMgLOver12) {
  RobotDescription d;
  d.segments.push_back(testing::tableTwoSegment(true));  // S2 alone: 0.639 kg, 0.3 m
  d.gravity = Vector3(0, 0, -9.81);
  Fixture f(d);
  Data data(f.model);
  const double h = 1e-5;
  const double gp = computeGravity(f.model, data, Vector3(h, 0, 0))[0];
  const double gm = computeGravity(f.model, data, Vector3(-h, 0, 0))[0];
  EXPECT_NEAR((gp - gm) / (2 * h), -0.639 * 9.81 * 0.3 / 12.0, 1e-9);
}

// Kinetic energy ½ q̇ᵀ M q̇ equals a direct fine quadrature of ½ m|ṗ|² + ½ ω_bᵀ I ω_b over the
// backbone.
TEST(MassMatrix, KineticEnergyMatchesDirectIntegrationOverBackbone) {
  Fixture f(testing::sampleSv2());
  f.model.bodies.clear();
  std::mt19937_64 rng(5);
  const VectorX q = randomQ(rng, f.model);
  const VectorX v = testing::uniformVector(rng, f.model.nq, -1.0, 1.0);
  Data data(f.model);
  computeDynamicsTerms(f.model, data, q, v);
  forwardKinematics(f.model, data, q);
  double T = 0.0;
  const int samples = 400;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, f.model.nq);
  for (int seg = 0; seg < 2; ++seg) {
    const SegmentModel& s = f.model.segments[static_cast<std::size_t>(seg)];
    for (int k = 0; k < samples; ++k) {
      const double sigma = (k + 0.5) / samples;  // midpoint rule, error ~ 1/samples²
      frameJacobian(f.model, data, q, seg, sigma, J);
      const Eigen::Matrix<double, 6, 1> twist = J * v;
      const Matrix3 R = framePose(f.model, data, q, seg, sigma).linear();
      const Vector3 wb = R.transpose() * twist.tail<3>();
      const double dm = s.mass / samples;
      const Vector3 inertia(
          dm * s.radius * s.radius / 4, dm * s.radius * s.radius / 4, dm * s.radius * s.radius / 2);
      T += 0.5 * dm * twist.head<3>().squaredNorm() + 0.5 * wb.dot(inertia.cwiseProduct(wb));
    }
  }
  EXPECT_NEAR(data.kinetic_energy, T, 1e-5 * T);
}

TEST(MassMatrix, DefaultQuadratureIsConverged) {
  RobotDescription coarse = testing::sampleSv2();
  RobotDescription fine = testing::sampleSv2();
  fine.quadrature_points = 24;
  Fixture a(coarse);
  Fixture b(fine);
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorX q = randomQ(rng, a.model, 1.2);
    const MatrixX Ma = massMatrix(a.model, q);
    const MatrixX Mb = massMatrix(b.model, q);
    EXPECT_TRUE(compareMatrices(Ma, Mb, 1e-12 * Mb.cwiseAbs().maxCoeff()));
  }
}

TEST(Dynamics, ContinuousAtStraightConfigurationAndAcrossSeriesSwitch) {
  Fixture f(testing::sampleSv2());
  Data a(f.model);
  Data b(f.model);
  const VectorX v = VectorX::Constant(f.model.nq, 0.5);
  VectorX q0 = VectorX::Zero(f.model.nq);
  VectorX q1 = q0;
  q1[0] = 1e-9;
  q1[3] = -2e-9;
  computeDynamicsTerms(f.model, a, q0, v);
  computeDynamicsTerms(f.model, b, q1, v);
  // A 1e-9 rad bend changes the terms by O(1e-9)·|∂/∂q| (|∂M/∂q|, |∂G/∂q| < 1 here): no ε-bias,
  // no jump, no NaN at the straight configuration.
  EXPECT_TRUE(compareMatrices(a.M, b.M, 1e-8));
  EXPECT_TRUE(compareMatrices(a.C, b.C, 1e-8));
  EXPECT_TRUE(compareMatrices(a.G, b.G, 1e-8));
  EXPECT_TRUE(a.M.allFinite() && a.C.allFinite() && a.G.allFinite());
  // across Δ = 0.1, where the PCC functions switch from series to closed form
  const Vector3 dir = Vector3(0.6, 0.8, 0.0);
  VectorX qa = q0;
  VectorX qb = q0;
  qa.head<2>() = (math::kSeriesThreshold * (1 - 1e-12)) * dir.head<2>();
  qb.head<2>() = (math::kSeriesThreshold * (1 + 1e-12)) * dir.head<2>();
  computeDynamicsTerms(f.model, a, qa, v);
  computeDynamicsTerms(f.model, b, qb, v);
  EXPECT_TRUE(compareMatrices(a.M, b.M, 1e-12));
  EXPECT_TRUE(compareMatrices(a.C, b.C, 1e-10));
  EXPECT_TRUE(compareMatrices(a.G, b.G, 1e-11));
}

TEST(Dynamics, InverseOfForwardDynamicsIsIdentity) {
  std::mt19937_64 rng(7);
  for (const auto& d : robots()) {
    Fixture f(d);
    Data data(f.model);
    const VectorX q = randomQ(rng, f.model);
    const VectorX v = testing::uniformVector(rng, f.model.nq, -1.0, 1.0);
    const VectorX tau = testing::uniformVector(rng, f.model.nq, -0.5, 0.5);
    const VectorX qdd = forwardDynamics(f.model, data, q, v, tau);
    const VectorX tau_back = inverseDynamics(f.model, data, q, v, qdd);
    EXPECT_TRUE(compareMatrices(tau_back, tau, 1e-10));
  }
}

// A corrupt state (NaN in q) must not give finite accelerations (the integrators reject a
// non-finite step): the mass matrix factorisation reports it, and the next finite state is fine.
TEST(Dynamics, ForwardDynamicsOfACorruptStateIsNotFinite) {
  Fixture f(testing::sampleSv2());
  Data data(f.model);
  const VectorX v = VectorX::Zero(f.model.nq);
  const VectorX tau = VectorX::Zero(f.model.nq);
  VectorX q = VectorX::Zero(f.model.nq);
  q[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(forwardDynamics(f.model, data, q, v, tau).allFinite());
  MatrixX dv(f.model.nq, f.model.nq);
  velocityJacobian(f.model, data, q, v, dv);
  EXPECT_FALSE(dv.allFinite());
  q[0] = 0.1;
  const VectorX qdd = forwardDynamics(f.model, data, q, v, tau);
  ASSERT_TRUE(qdd.allFinite());
  EXPECT_TRUE(compareMatrices(inverseDynamics(f.model, data, q, v, qdd), tau, 1e-10));
}

// dE/dt = τᵀq̇ − q̇ᵀDq̇ along the dynamics, with E = T + U_g + U_e.
TEST(Dynamics, PowerBalanceHolds) {
  std::mt19937_64 rng(8);
  for (const auto& d : robots()) {
    Fixture f(d);
    Data data(f.model);
    const VectorX q = randomQ(rng, f.model);
    const VectorX v = testing::uniformVector(rng, f.model.nq, -1.0, 1.0);
    const VectorX tau = testing::uniformVector(rng, f.model.nq, -0.5, 0.5);
    const VectorX a = forwardDynamics(f.model, data, q, v, tau);
    const double h = 1e-6;
    Data w(f.model);
    const double Ep = computeMechanicalEnergy(f.model, w, q + h * v, v + h * a);
    const double Em = computeMechanicalEnergy(f.model, w, q - h * v, v - h * a);
    const double dEdt = (Ep - Em) / (2 * h);
    const double expected = tau.dot(v) - v.dot(f.model.damping.cwiseProduct(v));
    EXPECT_NEAR(dEdt, expected, 1e-6 * std::max(1.0, std::abs(expected))) << d.name;
  }
}

// With D = 0 and τ = 0 the energy is conserved by RK4; the drift shrinks with the step (~h⁴).
TEST(Dynamics, EnergyConservedWithoutDampingAndDriftShrinksWithStep) {
  Fixture f(testing::sampleSv2());
  f.model.damping.setZero();
  const VectorX zero = VectorX::Zero(f.model.nq);
  auto drift = [&](double dt) {
    Data data(f.model);
    VectorX q = VectorX::Zero(f.model.nq);
    q << 0.3, -0.2, 0.002, 0.4, 0.1;
    VectorX v = VectorX::Zero(f.model.nq);
    const double E0 = computeMechanicalEnergy(f.model, data, q, v);
    const int steps = static_cast<int>(std::lround(0.1 / dt));
    double worst = 0.0;
    for (int s = 0; s < steps; ++s) {
      const VectorX a1 = forwardDynamics(f.model, data, q, v, zero);
      const VectorX q2 = q + 0.5 * dt * v, v2 = v + 0.5 * dt * a1;
      const VectorX a2 = forwardDynamics(f.model, data, q2, v2, zero);
      const VectorX q3 = q + 0.5 * dt * v2, v3 = v + 0.5 * dt * a2;
      const VectorX a3 = forwardDynamics(f.model, data, q3, v3, zero);
      const VectorX q4 = q + dt * v3, v4 = v + dt * a3;
      const VectorX a4 = forwardDynamics(f.model, data, q4, v4, zero);
      q += dt / 6 * (v + 2 * v2 + 2 * v3 + v4);
      v += dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
      worst = std::max(worst, std::abs(computeMechanicalEnergy(f.model, data, q, v) - E0));
    }
    return worst / std::abs(E0);
  };
  const double d1 = drift(2e-4);
  const double d2 = drift(1e-4);
  EXPECT_LT(d1, 1e-6);
  EXPECT_LT(d2, d1 / 8.0);  // fourth order: ideally 16×
}

TEST(Dynamics, GravityPotentialIsSubdivisionInvariant) {
  RobotDescription one;
  SegmentDescription s = testing::tableTwoSegment(false);
  s.rest_length = 0.2;
  s.mass = 0.4;
  one.segments.push_back(s);
  RobotDescription two;
  s.rest_length = 0.1;
  s.mass = 0.2;
  two.segments = {s, s};
  Fixture a(one);
  Fixture b(two);
  Data da(a.model);
  Data db(b.model);
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    Vector3 q = testing::uniformVector(rng, 3, -1.5, 1.5);
    q[2] *= 0.02;
    VectorX q2(6);
    q2.head<3>() = q / 2;
    q2.tail<3>() = q / 2;
    computeDynamicsTerms(a.model, da, q, Vector3::Zero());
    computeDynamicsTerms(b.model, db, q2, VectorX::Zero(6));
    EXPECT_NEAR(da.gravity_energy, db.gravity_energy, 1e-14);
    EXPECT_TRUE(compareMatrices(da.segment_tip[0].matrix(), db.segment_tip[1].matrix(), 1e-14));
  }
}

TEST(Dynamics, HotPathDoesNotAllocate) {
  Fixture f(testing::sampleSv2());
  Data data(f.model);
  VectorX q(5);
  q << 0.3, -0.2, 0.002, 0.4, 0.1;
  const VectorX v = VectorX::Constant(5, 0.2);
  const VectorX tau = VectorX::Constant(5, 0.1);
  forwardDynamics(f.model, data, q, v, tau);  // warm-up
  const testing::AllocationCounter counter;
  for (int i = 0; i < 10; ++i) {
    computeDynamicsTerms(f.model, data, q, v);
    forwardDynamics(f.model, data, q, v, tau);
    computeGravity(f.model, data, q);
  }
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace softshape
