// The sampled PD loop's stability (control::analyseSampledPd) against the closed-form derivative
// bound of one coordinate (control::maxStableDerivativeGain), and the thesis's M1 PD gains
// (K_P = 32, K_D = 3, Table IV) on SV1, which the simulator shows diverging at 100 Hz, in a limit
// cycle at 1 kHz and settling from 2 kHz.

#include "softshape/control/sampled_stability.hpp"

#include <cmath>
#include <gtest/gtest.h>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::control {
namespace {

Model sv1() {
  return buildModel(loadRobot("sv1").value()).value();
}

VectorX target() {
  VectorX q(3);
  q << 0.2, 0.0, 0.0;
  return q;
}

/// The one-coordinate velocity recursion's factor, written out independently of the library.
double recursionFactor(double m, double d, double period_s, double kd) {
  const double decay = std::exp(-d * period_s / m);
  return decay - kd / d * (1.0 - decay);
}

TEST(SampledStability, TheBoundIsWhereTheOneCoordinateRecursionReachesMinusOne) {
  for (const double m : {7e-4, 0.05, 1.0}) {
    for (const double d : {0.1, 2.89, 40.0}) {
      for (const double period : {1e-4, 1e-3, 1e-2}) {
        const double bound = maxStableDerivativeGain(m, d, period);
        EXPECT_NEAR(recursionFactor(m, d, period, bound), -1.0, 1e-9)
            << "m " << m << " d " << d << " T " << period;
        EXPECT_LT(std::abs(recursionFactor(m, d, period, bound * (1 - 1e-6))), 1.0);
        EXPECT_GT(std::abs(recursionFactor(m, d, period, bound * (1 + 1e-6))), 1.0);
        EXPECT_GE(bound, d);  // a gain up to the coordinate's own damping is always stable
      }
    }
  }
  EXPECT_DOUBLE_EQ(maxStableDerivativeGain(7e-4, 0.0, 1e-3), 2 * 7e-4 / 1e-3);  // undamped: 2m/T
  EXPECT_NEAR(maxStableDerivativeGain(7e-4, 1e-9, 1e-3), 2 * 7e-4 / 1e-3, 1e-9);
}

/// K_D at which the sampled loop's spectral radius crosses 1 (bisection; K_P fixed).
double criticalKd(const Model& model, double kp, double period_s) {
  double lo = 0.0;
  double hi = 100.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    const auto r = analyseSampledPd(
        model, target(), VectorX::Constant(1, kp), VectorX::Constant(1, mid), period_s);
    EXPECT_TRUE(r);
    (r->spectral_radius < 1.0 ? lo : hi) = mid;
  }
  return lo;
}

TEST(SampledStability, TheRobotsCriticalDerivativeGainIsTheBendingCoordinatesClosedFormBound) {
  // SV1 about Δx = 0.2 rad: the bending coordinates have M_ii ≈ 7.0e-4 kg·m²/rad² and the
  // Kelvin–Voigt damping D_ii = 2.89 N·m·s/rad, so m/d ≈ 0.24 ms: a K_D above ≈ D_ii needs
  // sampling much faster than that.
  const Model model = sv1();
  Data data(model);
  computeDynamicsTerms(model, data, target(), VectorX::Zero(3));
  for (const double hz : {100.0, 1000.0, 2000.0, 5000.0}) {
    const double period = 1.0 / hz;
    const double closed_form =
        std::min(maxStableDerivativeGain(data.M(0, 0), model.damping[0], period),
                 maxStableDerivativeGain(data.M(1, 1), model.damping[1], period));
    // The coupled loop (K_P, stiffness and gravity included) against the velocity-only bound of
    // one coordinate, which leaves out the position feedback (its share of a period's velocity
    // change is K_P T² / M_ii: 4.6 at 100 Hz, 0.05 at 1 kHz). Measured: the coupled bound is lower
    // by 4.8 % at 100 Hz (2.753 against 2.891), 0.29 % at 1 kHz, 0.07 % at 2 kHz, 0.01 % at 5 kHz.
    const double coupled = criticalKd(model, 32.0, period);
    EXPECT_LT(coupled, closed_form) << hz << " Hz";
    EXPECT_GT(coupled, (hz < 1000.0 ? 0.94 : 0.995) * closed_form) << hz << " Hz";
  }
}

TEST(SampledStability, TheThesisM1PdGainsNeedSamplingFasterThan1kHz) {
  const Model model = sv1();
  const VectorX kp = VectorX::Constant(1, 32.0);
  const auto at = [&](double kd, double hz) {
    return analyseSampledPd(model, target(), kp, VectorX::Constant(1, kd), 1.0 / hz).value();
  };
  // Continuous-time control (the thesis's Simulink model): stable.
  EXPECT_LT(at(3.0, 100.0).continuous_max_real, 0.0);
  // Sampled: unstable at the thesis's 100 Hz and at 1 kHz, stable at 2 kHz; K_D = 2 is stable at
  // 100 Hz. Without K_D the loop is stable at every rate: the derivative term is the cause.
  EXPECT_GT(at(3.0, 100.0).spectral_radius, 1.0);
  EXPECT_GT(at(3.0, 1000.0).spectral_radius, 1.0);
  EXPECT_LT(at(3.0, 2000.0).spectral_radius, 1.0);
  EXPECT_LT(at(2.0, 100.0).spectral_radius, 1.0);
  for (const double hz : {100.0, 1000.0, 2000.0})
    EXPECT_LT(at(3.0, hz).spectral_radius_without_kd, 1.0);
}

TEST(SampledStability, RefusesBadSizesAndPeriods) {
  const Model model = sv1();
  const VectorX one = VectorX::Constant(1, 1.0);
  auto r = analyseSampledPd(model, VectorX::Zero(2), one, one, 0.01);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "sampled PD analysis: q* has 2 entries: expected 3");
  r = analyseSampledPd(model, target(), VectorX::Constant(2, 1.0), one, 0.01);
  ASSERT_FALSE(r);
  EXPECT_EQ(
      r.error().message,
      "sampled PD analysis: K_P has 2 entries: expected 1 or 3 (one per actuated coordinate)");
  r = analyseSampledPd(model, target(), one, one, 0.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("expected > 0"), std::string::npos);
}

}  // namespace
}  // namespace softshape::control
