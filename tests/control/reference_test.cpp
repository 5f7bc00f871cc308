#include "softshape/control/reference.hpp"

#include <gtest/gtest.h>
#include <limits>

#include "softshape/dynamics/dynamics.hpp"

#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape::control {
namespace {

using softshape::testing::compareMatrices;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(SetpointReference, SequenceSelectsTargetByTime) {
  const Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  const VectorX a = Eigen::Vector3d(0.2, 0.0, 0.0);
  const VectorX b = Eigen::Vector3d(0.0, -0.1, 0.001);
  const VectorX c = Eigen::Vector3d(-0.3, 0.1, 0.0);
  const auto ref = SetpointReference::create(sv1, {{a, 2.0}, {b, 0.5}, {c, kInf}});
  ASSERT_TRUE(ref) << ref.error().message;
  EXPECT_EQ(ref->size(), 3);
  EXPECT_DOUBLE_EQ(ref->startTime(2), 2.5);
  EXPECT_EQ(ref->indexAt(-1.0), 0);
  EXPECT_EQ(ref->indexAt(0.0), 0);
  EXPECT_EQ(ref->indexAt(1.999), 0);
  EXPECT_EQ(ref->indexAt(2.0), 1);
  EXPECT_EQ(ref->indexAt(2.49), 1);
  EXPECT_EQ(ref->indexAt(2.5), 2);
  EXPECT_EQ(ref->indexAt(1e9), 2);
  EXPECT_TRUE(compareMatrices(ref->actuatedAt(2.2), b, 0.0));
  // steady actuation τ̄ = G_a(q̄) + K q̄
  Data data(sv1);
  computeGravity(sv1, data, b);
  EXPECT_TRUE(compareMatrices(ref->steadyTorque(1), data.G + sv1.stiffness.cwiseProduct(b), 1e-12));
  // lookup does not allocate
  const softshape::testing::AllocationCounter counter;
  double sum = 0.0;
  for (int k = 0; k < 400; ++k) sum += ref->actuatedAt(0.01 * k)[0];
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_NEAR(sum, 200 * 0.2 + 50 * 0.0 + 150 * -0.3, 1e-12);
}

TEST(SetpointReference, SetupErrors) {
  const Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  const auto err = [&](const std::vector<Setpoint>& sps,
                       TargetSpace space = TargetSpace::kActuated) {
    const auto r = SetpointReference::create(sv1, sps, space);
    return r ? std::string("<ok>") : r.error().message;
  };
  const VectorX a = Eigen::Vector3d(0.2, 0.0, 0.0);
  EXPECT_EQ(err({}), "set-point sequence: expected at least one target");
  EXPECT_EQ(err({{Eigen::Vector2d(0.1, 0.0), 1.0}}),
            "set-point 0: target has 2 entries: expected 3 (actuated coordinates)");
  EXPECT_EQ(err({{a, 1.0}, {a, 0.0}}),
            "set-point 1: hold_time = 0: expected > 0 (an infinite hold only for the last target)");
  EXPECT_EQ(
      err({{a, kInf}, {a, 1.0}}),
      "set-point 0: hold_time = inf: expected > 0 (an infinite hold only for the last target)");
  EXPECT_EQ(err({{Eigen::Vector3d(0.1, std::numeric_limits<double>::quiet_NaN(), 0.0), 1.0}}),
            "set-point 0: target (0.1, nan, 0) is not finite");
  EXPECT_EQ(err({{Eigen::Vector2d(0.3, 0.0), 1.0}}, TargetSpace::kPassive),
            "set-point sequence: passive targets given, but model 'sv1-test' has no passive "
            "coordinates");
}

TEST(SetpointReference, PassiveTargetsAreSolvedOnceAtSetup) {
  const Model sv2 = buildModel(softshape::testing::sampleSv2()).value();
  ASSERT_EQ(sv2.numUnactuated(), 2);
  const VectorX t0 = Eigen::Vector2d(0.3, 0.0);
  const VectorX t1 = Eigen::Vector2d(0.0, -0.2);
  const auto ref = SetpointReference::create(sv2, {{t0, 3.0}, {t1, kInf}}, TargetSpace::kPassive);
  ASSERT_TRUE(ref) << ref.error().message;
  Data data(sv2);
  for (int i = 0; i < 2; ++i) {
    const VectorX& q_bar = ref->full(i);
    const VectorX& target = i == 0 ? t0 : t1;
    computeGravity(sv2, data, q_bar);
    for (int j = 0; j < 2; ++j) {
      const int k = sv2.unactuated_indices[static_cast<std::size_t>(j)];
      EXPECT_DOUBLE_EQ(q_bar[k], target[j]);
      EXPECT_NEAR(data.G[k] + sv2.stiffness[k] * q_bar[k], 0.0, 1e-8) << "passive equilibrium";
    }
    for (int j = 0; j < 3; ++j) {
      const int k = sv2.actuated_indices[static_cast<std::size_t>(j)];
      EXPECT_DOUBLE_EQ(ref->actuated(i)[j], q_bar[k]);
      EXPECT_NEAR(ref->steadyTorque(i)[j], data.G[k] + sv2.stiffness[k] * q_bar[k], 1e-8);
    }
  }
  EXPECT_GT(ref->actuated(0).head<2>().norm(), 0.01);
  EXPECT_TRUE(compareMatrices(ref->actuatedAt(5.0), ref->actuated(1), 0.0));
}

TEST(SetpointReference, InfeasiblePassiveTargetFailsSetupWithMessage) {
  const Model sv2 = buildModel(softshape::testing::sampleSv2()).value();
  // K_uu q̄_u = 0.587 · 3 N·m exceeds any gravity moment S2 can produce (≈ m g L/2 ≈ 0.94 N·m)
  const auto ref = SetpointReference::create(
      sv2,
      {{Eigen::Vector2d(0.3, 0.0), 1.0}, {Eigen::Vector2d(3.0, 0.0), kInf}},
      TargetSpace::kPassive);
  ASSERT_FALSE(ref);
  const std::string& msg = ref.error().message;
  EXPECT_NE(msg.find("set-point 1: passive target q_u = (3, 0) is infeasible"), std::string::npos)
      << msg;
}

}  // namespace
}  // namespace softshape::control
