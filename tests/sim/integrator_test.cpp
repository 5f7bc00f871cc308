#include "softshape/sim/integrator.hpp"

#include <gtest/gtest.h>

#include "sim_test_support.hpp"

namespace softshape::sim {
namespace {

using namespace testing_support;

double maxDeviation(const MatrixX& a, const MatrixX& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

class SimIntegratorsVsCvode : public ::testing::TestWithParam<int> {
 protected:
  Model model() const { return GetParam() == 1 ? sv1() : sv2(); }
};

constexpr double kDuration = 0.5;

TEST_P(SimIntegratorsVsCvode, SdirkDefaultWithin1e6) {
  const Model m = model();
  const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), kDuration);
  IntegratorStats stats;
  const MatrixX q = freeRun(m, IntegratorKind::kSdirk, {}, kDuration, &stats);
  const double dev = maxDeviation(q, ref);
  EXPECT_LE(dev, 1e-6);
  EXPECT_GT(dev, 0.0);  // a different method: not bit-identical
  EXPECT_GT(stats.steps, 0);
  EXPECT_GT(stats.jacobian_evals, 0);
  EXPECT_GT(stats.newton_iterations, 0);
  // The motion is visible (the comparison is not trivially between two rest states).
  EXPECT_GT((ref.row(0) - ref.row(ref.rows() - 1)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_P(SimIntegratorsVsCvode, SdirkTightToleranceConverges) {
  const Model m = model();
  const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), kDuration);
  IntegratorOptions loose;
  loose.rtol = 1e-3;
  loose.atol = 1e-6;
  IntegratorOptions tight;
  tight.rtol = 1e-8;
  tight.atol = 1e-11;
  const double e_loose = maxDeviation(freeRun(m, IntegratorKind::kSdirk, loose, kDuration), ref);
  const double e_tight = maxDeviation(freeRun(m, IntegratorKind::kSdirk, tight, kDuration), ref);
  EXPECT_LE(e_tight, 2e-8);
  EXPECT_LT(e_tight, e_loose);
  EXPECT_GT(e_loose, 1e-9);
}

TEST_P(SimIntegratorsVsCvode, Rk4SmallStepAgrees) {
  const Model m = model();
  const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), kDuration);
  IntegratorOptions o;
  o.fixed_step = 5e-5;
  IntegratorStats stats;
  const double dev = maxDeviation(freeRun(m, IntegratorKind::kRk4, o, kDuration, &stats), ref);
  EXPECT_LE(dev, 1e-8);
  EXPECT_EQ(stats.steps, static_cast<long>(kDuration / 5e-5 + 0.5));
  EXPECT_EQ(stats.rhs_evals, 4 * stats.steps);
}

TEST_P(SimIntegratorsVsCvode, ImplicitEulerIsFirstOrder) {
  const Model m = model();
  const MatrixX ref = freeRun(m, IntegratorKind::kCvode, cvodeReference(), kDuration);
  IntegratorOptions o;
  o.fixed_step = 1e-3;
  const double e1 = maxDeviation(freeRun(m, IntegratorKind::kImplicitEuler, o, kDuration), ref);
  o.fixed_step = 5e-4;
  const double e2 = maxDeviation(freeRun(m, IntegratorKind::kImplicitEuler, o, kDuration), ref);
  o.fixed_step = 2.5e-4;
  const double e3 = maxDeviation(freeRun(m, IntegratorKind::kImplicitEuler, o, kDuration), ref);
  EXPECT_NEAR(e1 / e2, 2.0, 0.3);
  EXPECT_NEAR(e2 / e3, 2.0, 0.2);
  EXPECT_LT(e3, 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Robots,
                         SimIntegratorsVsCvode,
                         ::testing::Values(1, 2),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return "SV" + std::to_string(p.param);
                         });

TEST(SimIntegrators, SdirkCarriesItsStepAcrossHolds) {
  // CVODE restarts at order 1 with a tiny step after every re-initialisation; the one-step method
  // keeps its step: far fewer steps over the same 100 holds.
  const Model m = sv2();
  IntegratorStats cv, sd;
  IntegratorOptions o;  // same tolerances for both
  (void)freeRun(m, IntegratorKind::kCvode, o, 1.0, &cv);
  (void)freeRun(m, IntegratorKind::kSdirk, o, 1.0, &sd);
  EXPECT_LT(sd.steps, cv.steps);
  EXPECT_LT(sd.jacobian_evals, sd.steps);  // Jacobian reuse
  EXPECT_LT(sd.steps, 5 * 100);            // a handful of steps per 10 ms hold
}

TEST(SimIntegrators, ImplicitMethodsStableAtTheControlPeriodWhereRk4Diverges) {
  const Model m = sv1();
  Plant plant(m);
  const State x0 = bentState(m);
  const double e0 = plant.energy(x0);
  for (const auto kind : {IntegratorKind::kImplicitEuler,
                          IntegratorKind::kSdirk,
                          IntegratorKind::kRosenbrock,
                          IntegratorKind::kRosenbrock2,
                          IntegratorKind::kRk4}) {
    IntegratorOptions o;
    o.fixed_step = 0.01;
    o.max_step = 0.01;
    o.initial_step = 0.01;
    auto integ = makeIntegrator(kind, plant.stateSize(), o);
    State x = x0;
    AdvanceStatus status = AdvanceStatus::kOk;
    const Input u = Input::zero(m);
    for (int k = 0; k < 100 && status == AdvanceStatus::kOk; ++k) {
      status = integ->advance(plant, x, 0.01 * k, 0.01 * (k + 1), u);
    }
    if (kind == IntegratorKind::kRk4) {
      EXPECT_TRUE(status == AdvanceStatus::kNonFinite || !(x.cwiseAbs().maxCoeff() < 1e3));
    } else {
      ASSERT_EQ(status, AdvanceStatus::kOk) << integratorName(kind);
      EXPECT_TRUE(x.allFinite());
      EXPECT_LT(plant.energy(x), e0) << integratorName(kind);
    }
  }
}

TEST(SimIntegrators, ResetClearsStatistics) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kSdirk, plant.stateSize());
  State x = bentState(m);
  ASSERT_EQ(integ->advance(plant, x, 0.0, 0.01, Input::zero(m)), AdvanceStatus::kOk);
  EXPECT_GT(integ->stats().steps, 0);
  integ->reset();
  EXPECT_EQ(integ->stats().steps, 0);
  EXPECT_EQ(integ->stats().rhs_evals, 0);
}

}  // namespace
}  // namespace softshape::sim
