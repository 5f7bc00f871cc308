#include "softshape/dynamics/equilibrium.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <random>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/kinematics/kinematics.hpp"

#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

using testing::compareMatrices;

TEST(Equilibrium, RecoversConfigurationFromItsStaticForce) {
  const Model model = buildModel(testing::sampleSv2()).value();
  Data data(model);
  VectorX q_star(5);
  q_star << 0.25, -0.1, -0.003, 0.3, 0.05;
  const VectorX tau = computeGravity(model, data, q_star) + model.stiffness.cwiseProduct(q_star);
  const auto result = solveEquilibrium(model, data, tau, VectorX::Zero(5));
  ASSERT_EQ(result.status, SolveStatus::kConverged) << result.message;
  EXPECT_TRUE(compareMatrices(result.q, q_star, 1e-9));
  EXPECT_LT(result.residual, 1e-10);
}

// A pure tip moment bends a weightless segment to the Euler–Bernoulli constant curvature:
// Δ = M L0 / (E I).
TEST(Equilibrium, PureTipMomentGivesEulerBernoulliCurvature) {
  RobotDescription d;
  d.segments.push_back(testing::tableTwoSegment(false));
  d.gravity = Vector3::Zero();
  const Model model = buildModel(d).value();
  Data data(model);
  const double moment = 0.5;  // about +y [N·m]: bends toward +x
  // generalised force of a world moment m at the tip: J_ωᵀ m (the equilibrium is planar, J_ω exact)
  VectorX q = Vector3::Zero();
  for (int it = 0; it < 5; ++it) {  // fixed point: τ depends on q through J_ω
    forwardKinematics(model, data, q);
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 3);
    frameJacobian(model, data, q, 0, 1.0, J);
    const VectorX tau = J.bottomRows<3>().transpose() * Vector3(0, moment, 0);
    q = solveEquilibrium(model, data, tau, q).q;
  }
  const double E = 3.67e5;
  const double I = M_PI * std::pow(0.0325, 4) / 4;
  EXPECT_NEAR(q[0], moment * 0.095 / (E * I), 1e-12);
  EXPECT_NEAR(q[1], 0.0, 1e-14);
  EXPECT_NEAR(q[2], 0.0, 1e-14);
}

TEST(UnderactuatedReference, ResidualVanishesAtPassiveTarget) {
  const Model model = buildModel(testing::sampleSv2()).value();
  Data data(model);
  Eigen::Vector2d q_u(0.3, 0.0);
  const auto ref = solveUnderactuatedReference(model, data, q_u, Vector3::Zero());
  ASSERT_EQ(ref.status, SolveStatus::kConverged) << ref.message;
  // verify independently: G_u + K_uu q̄_u at the returned q̄
  const VectorX& G = computeGravity(model, data, ref.q_bar);
  for (int i = 0; i < 2; ++i) {
    const int idx = model.unactuated_indices[static_cast<std::size_t>(i)];
    EXPECT_NEAR(G[idx] + model.stiffness[idx] * ref.q_bar[idx], 0.0, 1e-9);
  }
  EXPECT_DOUBLE_EQ(ref.q_bar[3], 0.3);
  EXPECT_DOUBLE_EQ(ref.q_bar[2], 0.0);  // δL of S1 fixed at the guess
  // S1 must tilt toward +x so gravity bends the passive S2 further toward +x
  EXPECT_GT(ref.q_bar_a[0], 0.0);
  EXPECT_NEAR(ref.q_bar_a[1], 0.0, 1e-9);
  // the steady actuation holds the full equilibrium [τ̄; 0] = G(q̄) + K q̄
  VectorX tau_full = VectorX::Zero(5);
  for (int i = 0; i < 3; ++i)
    tau_full[model.actuated_indices[static_cast<std::size_t>(i)]] = ref.tau_bar_a[i];
  const auto eq = solveEquilibrium(model, data, tau_full, ref.q_bar);
  EXPECT_TRUE(compareMatrices(eq.q, ref.q_bar, 1e-8));
}

TEST(UnderactuatedReference, ReportsInfeasiblePassiveTarget) {
  const Model model = buildModel(testing::sampleSv2()).value();
  Data data(model);
  // S2's stiffness moment 0.587 N·m/rad × 3 rad far exceeds what its weight can produce.
  const auto ref =
      solveUnderactuatedReference(model, data, Eigen::Vector2d(3.0, 0.0), Vector3::Zero());
  EXPECT_NE(ref.status, SolveStatus::kConverged);
  EXPECT_FALSE(ref.message.empty());
}

TEST(UnderactuatedReference, FullyActuatedModelReturnsTheGuess) {
  const Model model = buildModel(testing::sampleSv1()).value();
  Data data(model);
  const Vector3 target(0.2, 0.0, 0.0);
  const auto ref = solveUnderactuatedReference(model, data, VectorX::Zero(0), target);
  ASSERT_EQ(ref.status, SolveStatus::kConverged);
  EXPECT_TRUE(compareMatrices(ref.q_bar_a, target, 0.0));
  const VectorX expected =
      computeGravity(model, data, target) + model.stiffness.cwiseProduct(target);
  EXPECT_TRUE(compareMatrices(ref.tau_bar_a, expected, 1e-14));
}

}  // namespace
}  // namespace softshape
