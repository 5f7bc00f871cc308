// The Rosenbrock-W integrators (ROS34PW2, ROS2): order of convergence with the exact and with
// perturbed Jacobians, agreement with CVODE, determinism, no allocation, energy decay (one step per
// hold in closed loop: tests/loop/sim_closed_loop_test.cpp).
#include <cmath>
#include <gtest/gtest.h>
#include <limits>

#include "softshape/sim/integrator.hpp"

#include "sim_test_support.hpp"
#include "softshape_testing.hpp"

namespace softshape::sim {
namespace {

using namespace testing_support;

/// SV1 made 100× softer and 1000× less damped: non-stiff at the convergence tests' steps (hλ ≲
/// 0.2), so the classical order shows (on the stiff robots the steps where round-off does not
/// dominate are in the stiff regime, where W-methods show order reduction with a perturbed
/// Jacobian).
Model softSv1() {
  auto d = softshape::testing::sampleSv1();
  for (auto& s : d.segments) {
    s.youngs_modulus *= 1e-2;
    s.damping_eta = *s.damping_eta * 0.1;  // D = ηK: 1e-3 of the damping
  }
  return buildModel(d).value();
}

/// State after `holds` free holds of 10 ms from the bent state, fixed steps of at most `h`.
State fixedStepRun(const Model& m,
                   double h,
                   int holds,
                   JacobianTransform transform = {},
                   IntegratorKind kind = IntegratorKind::kRosenbrock) {
  Plant plant(m);
  IntegratorOptions o;
  o.adaptive = false;
  o.fixed_step = h;
  auto integ = makeRosenbrockIntegrator(plant.stateSize(), o, std::move(transform), kind);
  State x = bentState(m);
  const Input u = Input::zero(m);
  for (int k = 0; k < holds; ++k) {
    EXPECT_EQ(integ->advance(plant, x, 0.01 * k, 0.01 * (k + 1), u), AdvanceStatus::kOk);
  }
  return x;
}

/// Observed order from three runs at h, h/2, h/4: log2 of the ratio of successive differences.
double observedOrder(const Model& m,
                     double h,
                     const JacobianTransform& transform = {},
                     IntegratorKind kind = IntegratorKind::kRosenbrock) {
  constexpr int kHolds = 5;
  const State a = fixedStepRun(m, h, kHolds, transform, kind);
  const State b = fixedStepRun(m, h / 2, kHolds, transform, kind);
  const State c = fixedStepRun(m, h / 4, kHolds, transform, kind);
  const double d1 = (a - b).head(m.nq).cwiseAbs().maxCoeff();
  const double d2 = (b - c).head(m.nq).cwiseAbs().maxCoeff();
  EXPECT_GT(d2, 1e-13);  // above round-off: the ratio means something
  return std::log2(d1 / d2);
}

TEST(SimRosenbrock, ThirdOrderWithTheExactJacobian) {
  const double p = observedOrder(softSv1(), 2e-3);
  EXPECT_NEAR(p, 3.0, 0.35) << p;
}

TEST(SimRosenbrock, ThirdOrderWithAHalvedJacobian) {  // W-method: any J keeps the order
  const double p = observedOrder(softSv1(), 2e-3, [](MatrixX& J) { J *= 0.5; });
  EXPECT_NEAR(p, 3.0, 0.35) << p;
}

TEST(SimRosenbrock, ThirdOrderWithoutTheStiffnessBlock) {  // ∂q̈/∂q = 0 in J
  const double p = observedOrder(softSv1(), 2e-3, [](MatrixX& J) {
    const Index nq = J.rows() / 2;
    J.bottomLeftCorner(nq, nq).setZero();
  });
  EXPECT_NEAR(p, 3.0, 0.35) << p;
}

TEST(SimRosenbrock2, SecondOrderWithTheExactJacobian) {
  const double p = observedOrder(softSv1(), 2e-3, {}, IntegratorKind::kRosenbrock2);
  EXPECT_NEAR(p, 2.0, 0.3) << p;
}

TEST(SimRosenbrock2, SecondOrderWithAHalvedJacobian) {  // W-method: any J keeps the order
  const double p = observedOrder(
      softSv1(), 2e-3, [](MatrixX& J) { J *= 0.5; }, IntegratorKind::kRosenbrock2);
  EXPECT_NEAR(p, 2.0, 0.3) << p;
}

// At a tolerance ten times tighter than the default the order-2 method reaches the default
// method's agreement with CVODE, with error control doing its job.
TEST(SimRosenbrock2, AgreesWithCvodeOnAFreeOscillation) {
  IntegratorOptions o;
  o.rtol = 1e-6;
  o.atol = 1e-9;
  for (const Model& m : {sv1(), sv2()}) {
    const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), 0.5);
    IntegratorStats stats;
    const MatrixX q = freeRun(m, IntegratorKind::kRosenbrock2, o, 0.5, &stats);
    const double dev = (q - ref).cwiseAbs().maxCoeff();
    EXPECT_LE(dev, 3e-6) << m.nq;
    EXPECT_GT(stats.steps, 0);
    // two stages a step; f(x) at a step's start is kept across its rejections
    EXPECT_LE(stats.rhs_evals, 2 * (stats.steps + stats.rejected_steps));
    EXPECT_GE(stats.rhs_evals, 2 * stats.steps);
  }
}

TEST(SimRosenbrock, DefaultAgreesWithCvodeOnAFreeOscillation) {
  for (const Model& m : {sv1(), sv2()}) {
    const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), 0.5);
    IntegratorStats stats;
    const MatrixX q = freeRun(m, IntegratorKind::kRosenbrock, {}, 0.5, &stats);
    const double dev = (q - ref).cwiseAbs().maxCoeff();
    EXPECT_LE(dev, 3e-6) << m.nq;
    EXPECT_GT(dev, 0.0);
    EXPECT_GT(stats.steps, 0);
    EXPECT_EQ(stats.newton_iterations, 0);  // linearly implicit
    EXPECT_GT((ref.row(0) - ref.row(ref.rows() - 1)).cwiseAbs().maxCoeff(), 1e-3);
  }
}

TEST(SimRosenbrock, TightToleranceConverges) {
  const Model m = sv2();
  const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), 0.5);
  IntegratorOptions loose;
  loose.rtol = 1e-3;
  loose.atol = 1e-6;
  IntegratorOptions tight;
  tight.rtol = 1e-8;
  tight.atol = 1e-11;
  const double e_loose =
      (freeRun(m, IntegratorKind::kRosenbrock, loose, 0.5) - ref).cwiseAbs().maxCoeff();
  const double e_tight =
      (freeRun(m, IntegratorKind::kRosenbrock, tight, 0.5) - ref).cwiseAbs().maxCoeff();
  EXPECT_LE(e_tight, 5e-8);
  EXPECT_LT(e_tight, e_loose);
}

TEST(SimRosenbrock, Deterministic) {
  const Model m = sv2();
  IntegratorStats a_stats, b_stats;
  const MatrixX a = freeRun(m, IntegratorKind::kRosenbrock, {}, 0.3, &a_stats);
  const MatrixX b = freeRun(m, IntegratorKind::kRosenbrock, {}, 0.3, &b_stats);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(a_stats.steps, b_stats.steps);
  EXPECT_EQ(a_stats.rhs_evals, b_stats.rhs_evals);
}

TEST(SimRosenbrock, NoAllocationInAdvanceAfterTheFirstCall) {
  const Model m = sv2();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kRosenbrock, plant.stateSize());
  State x = bentState(m);
  Input u = Input::zero(m);
  ASSERT_EQ(integ->advance(plant, x, 0.0, 0.01, u), AdvanceStatus::kOk);
  const long jacobians = integ->stats().jacobian_evals;
  const testing::AllocationCounter counter;  // operator new (Eigen's own mallocs are not seen)
  AdvanceStatus status = AdvanceStatus::kOk;
  for (int k = 1; k < 200 && status == AdvanceStatus::kOk; ++k) {
    u.tau[0] = 0.01 * std::sin(0.1 * k);  // a changing held input
    status = integ->advance(plant, x, 0.01 * k, 0.01 * (k + 1), u);
  }
  EXPECT_EQ(status, AdvanceStatus::kOk);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(integ->stats().jacobian_evals, jacobians);  // ∂q̈/∂q̇ refreshed on the way
}

TEST(SimRosenbrock, EnergyDecaysWithDampingAndNoInput) {
  for (const Model& m : {sv1(), sv2()}) {
    Plant plant(m);
    auto integ = makeIntegrator(IntegratorKind::kRosenbrock, plant.stateSize());
    State x = bentState(m);
    const Input u = Input::zero(m);
    double e = plant.energy(x);
    const double e0 = e;
    for (int k = 0; k < 200; ++k) {
      ASSERT_EQ(integ->advance(plant, x, 0.01 * k, 0.01 * (k + 1), u), AdvanceStatus::kOk);
      const double e_next = plant.energy(x);
      EXPECT_LE(e_next, e + 1e-9 * std::abs(e0)) << k;
      e = e_next;
    }
    EXPECT_LT(e, e0);
  }
}

TEST(SimRosenbrock, ResetClearsStatisticsAndCarriedState) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kRosenbrock, plant.stateSize());
  const Input u = Input::zero(m);
  State x = bentState(m);
  ASSERT_EQ(integ->advance(plant, x, 0.0, 0.01, u), AdvanceStatus::kOk);
  const State first = x;
  const long steps = integ->stats().steps;
  integ->reset();
  EXPECT_EQ(integ->stats().steps, 0);
  EXPECT_EQ(integ->stats().rhs_evals, 0);
  x = bentState(m);
  ASSERT_EQ(integ->advance(plant, x, 0.0, 0.01, u), AdvanceStatus::kOk);
  EXPECT_EQ((x - first).cwiseAbs().maxCoeff(), 0.0);  // as from a fresh object
  EXPECT_EQ(integ->stats().steps, steps);
}

// Fault injection: a corrupt Jacobian (NaN) makes W = I − hγJ unfactorisable; every step is then
// rejected as non-finite, the step size shrinks and advance() ends with a failure status. The
// state is never overwritten by a rejected step.
TEST(SimRosenbrock, CorruptJacobianEndsTheAdvanceWithAFailureStatus) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeRosenbrockIntegrator(plant.stateSize(), IntegratorOptions{}, [](MatrixX& J) {
    J(0, 0) = std::numeric_limits<double>::quiet_NaN();
  });
  const Input u = Input::zero(m);
  State x = bentState(m);
  const State before = x;
  const AdvanceStatus status = integ->advance(plant, x, 0.0, 0.01, u);
  EXPECT_NE(status, AdvanceStatus::kOk);
  EXPECT_EQ((x - before).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(integ->stats().steps, 0);
  EXPECT_GT(integ->stats().rejected_steps, 0);
}

TEST(SimRosenbrock, NamesRoundTrip) {
  for (const auto kind : {IntegratorKind::kRosenbrock,
                          IntegratorKind::kRosenbrock2,
                          IntegratorKind::kSdirk,
                          IntegratorKind::kCvode,
                          IntegratorKind::kRk4,
                          IntegratorKind::kImplicitEuler}) {
    const auto parsed = integratorFromName(integratorName(kind));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, kind);
    EXPECT_NE(integratorNameList().find(integratorName(kind)), std::string_view::npos);
  }
  EXPECT_FALSE(integratorFromName("radau").has_value());
  EXPECT_EQ(kDefaultIntegrator, IntegratorKind::kRosenbrock);
  EXPECT_EQ(makeIntegrator(kDefaultIntegrator, 4)->kind(), IntegratorKind::kRosenbrock);
}

}  // namespace
}  // namespace softshape::sim
