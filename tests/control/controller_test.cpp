#include "softshape/control/controller.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>

#include "softshape/dynamics/dynamics.hpp"

#include "sample_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape::control {
namespace {

using softshape::testing::compareMatrices;

// A dynamic-size 3-vector, as the controller's gain fields are: assigning a fixed Vector3 to them
// trips GCC 12's -Warray-bounds on Eigen's AVX-512 copy path (a false positive on a dead branch).
VectorX v3(double a, double b, double c) {
  VectorX v(3);
  v << a, b, c;
  return v;
}

class ControllerLaws : public ::testing::Test {
 protected:
  Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  Model sv2 = buildModel(softshape::testing::sampleSv2()).value();

  static ControllerConfig config(ControlLaw law) {
    ControllerConfig c;
    c.law = law;
    c.kp = v3(2.0, 3.0, 100.0);
    c.kd = v3(0.5, 0.25, 10.0);
    c.ki = v3(4.0, 8.0, 1000.0);
    return c;
  }
  // Hand-made inputs: e = (0.2, 0.3, 0.001), PD part = (−0.1, 0.4, 0.2).
  const Vector3 q{0.1, -0.2, 0.001};
  const Vector3 qdot{1.0, 2.0, -0.01};
  const Vector3 q_bar{0.3, 0.1, 0.002};
  const Vector3 pd{-0.1, 0.4, 0.2};
  static constexpr double kDt = 0.01;

  Vector3 tick(const Model& model,
               const ControllerParams& params,
               ControllerState& state,
               const VectorX& q_full,
               const VectorX& qdot_full,
               const Vector3& target,
               ControlStatus expected = ControlStatus::kOk) {
    Data data(model);
    Vector3 tau;
    const ControlStatus status =
        compute(model, data, params, state, q_full, qdot_full, target, kDt, tau);
    EXPECT_EQ(status, expected) << toString(status);
    return tau;
  }
  Vector3 gravityActuated(const Model& model, const VectorX& q_full) {
    Data data(model);
    computeGravity(model, data, q_full);
    Vector3 g;
    gatherActuated(model, data.G, g);
    return g;
  }
};

TEST_F(ControllerLaws, PdExact) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPd)).value();
  ControllerState state(sv1);
  EXPECT_TRUE(compareMatrices(tick(sv1, params, state, q, qdot, q_bar), pd, 1e-15));
  EXPECT_TRUE(compareMatrices(state.integral, Vector3::Zero(), 0.0)) << "PD does not integrate";
}

TEST_F(ControllerLaws, PidIntegratesTheErrorByRectangles) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPid)).value();
  ControllerState state(sv1);
  const Vector3 e(0.2, 0.3, 0.001);
  const Vector3 ki(4.0, 8.0, 1000.0);
  EXPECT_TRUE(compareMatrices(
      tick(sv1, params, state, q, qdot, q_bar), pd + ki.cwiseProduct(kDt * e), 1e-14));
  EXPECT_TRUE(compareMatrices(
      tick(sv1, params, state, q, qdot, q_bar), pd + ki.cwiseProduct(2 * kDt * e), 1e-14));
  EXPECT_TRUE(compareMatrices(state.integral, 2 * kDt * e, 1e-15));
}

TEST_F(ControllerLaws, PdPlusCompensatesGravityAtQAndElasticityAtTarget) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPdPlus)).value();
  ControllerState state(sv1);
  const Vector3 g = gravityActuated(sv1, q);
  ASSERT_GT(g.norm(), 1.0) << "gravity must matter for this check";
  const Vector3 k_q_bar = sv1.stiffness.cwiseProduct(q_bar);
  EXPECT_TRUE(compareMatrices(tick(sv1, params, state, q, qdot, q_bar), pd + g + k_q_bar, 1e-12));
  // Gravity at the current q, not at the target: G(q̄) differs.
  const Vector3 g_bar = gravityActuated(sv1, q_bar);
  EXPECT_GT((g_bar - g).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(ControllerLaws, PidPlusIsPdPlusWithIntegral) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPidPlus)).value();
  ControllerState state(sv1);
  const Vector3 e(0.2, 0.3, 0.001);
  const Vector3 expected = pd + gravityActuated(sv1, q) + sv1.stiffness.cwiseProduct(q_bar) +
                           Vector3(4.0, 8.0, 1000.0).cwiseProduct(kDt * e);
  EXPECT_TRUE(compareMatrices(tick(sv1, params, state, q, qdot, q_bar), expected, 1e-12));
}

TEST_F(ControllerLaws, PSatIdIntegratesTheScaledSaturatedError) {
  for (ControlLaw law : {ControlLaw::kPSatIDTanh, ControlLaw::kPSatIDPoly}) {
    for (bool gravity : {true, false}) {
      ControllerConfig c = config(law);
      c.p = 2;
      c.saturation_scale = v3(1.0, 10.0, 1000.0);
      c.psatid_gravity_compensation = gravity;
      const auto params = makeControllerParams(sv1, c).value();
      ControllerState state(sv1);
      // s_γ(e) = s(γ e)/γ with γ e = (0.2, 3, 1)
      const Vector3 s =
          law == ControlLaw::kPSatIDTanh
              ? Vector3(std::tanh(0.2), std::tanh(3.0) / 10, std::tanh(1.0) / 1000)
              : Vector3(
                    0.2 / std::sqrt(1.04), 3.0 / std::sqrt(10.0) / 10, 1.0 / std::sqrt(2.0) / 1000);
      Vector3 expected = pd + Vector3(4.0, 8.0, 1000.0).cwiseProduct(kDt * s);
      if (gravity) expected += gravityActuated(sv1, q);
      EXPECT_TRUE(compareMatrices(tick(sv1, params, state, q, qdot, q_bar), expected, 1e-12))
          << toString(law) << " gravity " << gravity;
    }
  }
}

TEST_F(ControllerLaws, Sv2UsesActuatedCoordinatesAndFullGravity) {
  ASSERT_EQ(sv2.nq, 5);
  ASSERT_EQ(sv2.numActuated(), 3);
  VectorX q_full(5), qdot_full(5);
  q_full << q, 0.4, -0.3;
  qdot_full << qdot, 7.0, 9.0;  // passive velocities must not enter
  const auto params = makeControllerParams(sv2, config(ControlLaw::kPdPlus)).value();
  ControllerState state(sv2);
  const Vector3 g = gravityActuated(sv2, q_full);
  VectorX q_straight = q_full;
  q_straight.tail(2).setZero();
  EXPECT_GT((g - gravityActuated(sv2, q_straight)).cwiseAbs().maxCoeff(), 1e-3)
      << "S2's shape must change G_a";
  const Vector3 k_a(sv2.stiffness[0], sv2.stiffness[1], sv2.stiffness[2]);
  EXPECT_TRUE(compareMatrices(
      tick(sv2, params, state, q_full, qdot_full, q_bar), pd + g + k_a.cwiseProduct(q_bar), 1e-12));
}

TEST_F(ControllerLaws, IntegralResetsAtZeroCrossingWhenEnabled) {
  for (bool reset : {false, true}) {
    ControllerConfig c = config(ControlLaw::kPid);
    c.reset_integral_on_zero_crossing = reset;
    const auto params = makeControllerParams(sv1, c).value();
    ControllerState state(sv1);
    const Vector3 zero = Vector3::Zero();
    (void)tick(sv1, params, state, zero, zero, v3(0.1, 0.1, 0.1));
    (void)tick(sv1, params, state, zero, zero, v3(0.1, 0.1, 0.1));
    // coordinate 0 crosses zero, coordinate 1 keeps its sign, coordinate 2 hits exactly 0
    (void)tick(sv1, params, state, zero, zero, v3(-0.05, 0.2, 0.0));
    if (reset) {
      EXPECT_DOUBLE_EQ(state.integral[0], kDt * -0.05);
    } else {
      EXPECT_DOUBLE_EQ(state.integral[0], kDt * (0.1 + 0.1 - 0.05));
    }
    EXPECT_DOUBLE_EQ(state.integral[1], kDt * (0.1 + 0.1 + 0.2));
    EXPECT_DOUBLE_EQ(state.integral[2], kDt * 0.2);
    // leaving zero on the other side of the last non-zero sign is also a crossing
    (void)tick(sv1, params, state, zero, zero, v3(-0.05, 0.2, -0.1));
    EXPECT_DOUBLE_EQ(state.integral[2], reset ? kDt * -0.1 : kDt * 0.1);
  }
}

TEST_F(ControllerLaws, AntiWindupBoundsTheIntegralTermAndUnwindsFast) {
  const Vector3 zero = Vector3::Zero();
  const Vector3 push(1.0, 1.0, 1.0);
  const Vector3 back(-0.5, -0.5, -0.5);
  // ki = (4, 8, 1000), limit 0.1 → bound on I = (0.025, 0.0125, 1e-4)
  const Vector3 bound(0.1 / 4, 0.1 / 8, 0.1 / 1000);
  Vector3 after_back[3];
  for (AntiWindup mode : {AntiWindup::kNone, AntiWindup::kClamp, AntiWindup::kConditional}) {
    ControllerConfig c = config(ControlLaw::kPid);
    c.anti_windup = mode;
    c.integral_limit = VectorX::Constant(1, 0.1);
    c.kd = VectorX::Constant(1, 0.0);
    const auto params = makeControllerParams(sv1, c).value();
    ControllerState state(sv1);
    bool saw_limit = false;
    for (int k = 0; k < 10; ++k) {
      Data data(sv1);
      Vector3 tau;
      const auto status = compute(sv1, data, params, state, zero, zero, push, kDt, tau);
      saw_limit = saw_limit || status == ControlStatus::kIntegralLimited;
      if (mode != AntiWindup::kNone) {
        EXPECT_TRUE(
            ((Vector3(4, 8, 1000).cwiseProduct(state.integral)).array().abs() <= 0.1 + 1e-15)
                .all());
      }
    }
    if (mode == AntiWindup::kNone) {
      EXPECT_FALSE(saw_limit);
      EXPECT_TRUE(compareMatrices(state.integral, Vector3::Constant(0.1), 1e-15));
    } else {
      EXPECT_TRUE(saw_limit);
    }
    if (mode == AntiWindup::kClamp) {
      EXPECT_TRUE(compareMatrices(state.integral, bound, 1e-15));
    }
    if (mode == AntiWindup::kConditional) {
      // last accepted value below the bound: floor(bound / 0.01) increments
      EXPECT_DOUBLE_EQ(state.integral[0], 0.02);
      EXPECT_DOUBLE_EQ(state.integral[1], 0.01);
      EXPECT_DOUBLE_EQ(state.integral[2], 0.0);
    }
    Data data(sv1);
    Vector3 tau;
    EXPECT_TRUE(isUsable(compute(sv1, data, params, state, zero, zero, back, kDt, tau)));
    after_back[static_cast<int>(mode)] = tau;
  }
  // After the error reverses the wound-up integral keeps pushing; the bounded ones do not.
  EXPECT_GT(after_back[0][0], after_back[1][0] + 0.2);
  EXPECT_GT(after_back[0][0], after_back[2][0] + 0.2);
}

TEST_F(ControllerLaws, DeadbandZeroesProportionalAndIntegralButNotDamping) {
  ControllerConfig c = config(ControlLaw::kPid);
  c.deadband = v3(0.05, 0.05, 1e-3);
  const auto params = makeControllerParams(sv1, c).value();
  ControllerState state(sv1);
  const Vector3 zero = Vector3::Zero();
  // inside the band on 0 and 2, outside on 1 (hard band: no shift)
  const Vector3 tau = tick(sv1, params, state, zero, qdot, v3(0.04, 0.06, -0.0009));
  EXPECT_DOUBLE_EQ(tau[0], -0.5 * qdot[0]);
  EXPECT_DOUBLE_EQ(tau[1], 3.0 * 0.06 - 0.25 * qdot[1] + 8.0 * kDt * 0.06);
  EXPECT_DOUBLE_EQ(tau[2], -10.0 * qdot[2]);
  EXPECT_DOUBLE_EQ(state.integral[0], 0.0);
  EXPECT_DOUBLE_EQ(state.integral[2], 0.0);
  EXPECT_DOUBLE_EQ(state.error[1], 0.06);
  // on the band edge the error counts
  const Vector3 tau_edge = tick(sv1, params, state, zero, zero, v3(0.05, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(tau_edge[0], 2.0 * 0.05 + 4.0 * kDt * 0.05);
}

TEST_F(ControllerLaws, NonFiniteInputGivesZeroTorqueAndKeepsState) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPid)).value();
  ControllerState state(sv1);
  (void)tick(sv1, params, state, q, qdot, q_bar);
  const VectorX integral = state.integral;
  Vector3 bad = q;
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(
      compareMatrices(tick(sv1, params, state, bad, qdot, q_bar, ControlStatus::kNonFiniteInput),
                      Vector3::Zero(),
                      0.0));
  EXPECT_TRUE(compareMatrices(state.integral, integral, 0.0));
  Data data(sv1);
  Vector3 tau = Vector3::Ones();
  EXPECT_EQ(compute(sv1, data, params, state, q, qdot, q_bar, -1.0, tau),
            ControlStatus::kNonFiniteInput);
  Eigen::Vector2d short_tau;
  EXPECT_EQ(compute(sv1, data, params, state, q, qdot, q_bar, kDt, short_tau),
            ControlStatus::kSizeMismatch);
  ControllerState wrong(2);
  EXPECT_EQ(compute(sv1, data, params, wrong, q, qdot, q_bar, kDt, tau),
            ControlStatus::kSizeMismatch);
}

TEST_F(ControllerLaws, ResetClearsIntegralAndSignMemory) {
  const auto params = makeControllerParams(sv1, config(ControlLaw::kPid)).value();
  ControllerState state(sv1);
  (void)tick(sv1, params, state, q, qdot, q_bar);
  EXPECT_GT(state.integral.norm(), 0.0);
  state.reset();
  EXPECT_EQ(state.integral.norm(), 0.0);
  EXPECT_EQ(state.last_error_sign.norm(), 0.0);
  EXPECT_TRUE(
      compareMatrices(tick(sv1, params, state, q, qdot, q_bar),
                      pd + Vector3(4.0, 8.0, 1000.0).cwiseProduct(kDt * Vector3(0.2, 0.3, 0.001)),
                      1e-14));
}

TEST_F(ControllerLaws, ComputeDoesNotAllocate) {
  VectorX q_full(5), qdot_full(5);
  q_full << q, 0.4, -0.3;
  qdot_full << qdot, 0.1, 0.2;
  Data data(sv2);
  VectorX tau(3);
  const VectorX target = q_bar;
  for (ControlLaw law : {ControlLaw::kPd,
                         ControlLaw::kPid,
                         ControlLaw::kPdPlus,
                         ControlLaw::kPidPlus,
                         ControlLaw::kPSatIDTanh,
                         ControlLaw::kPSatIDPoly}) {
    ControllerConfig c = config(law);
    c.anti_windup = AntiWindup::kClamp;
    c.integral_limit = VectorX::Constant(1, 0.5);
    c.deadband = VectorX::Constant(1, 1e-4);
    c.reset_integral_on_zero_crossing = true;
    const auto params = makeControllerParams(sv2, c).value();
    ControllerState state(sv2);
    const softshape::testing::AllocationCounter counter;
    for (int k = 0; k < 20; ++k) {
      const auto status = compute(sv2, data, params, state, q_full, qdot_full, target, kDt, tau);
      EXPECT_TRUE(isUsable(status));
    }
    EXPECT_EQ(counter.count(), 0u) << toString(law);
  }
}

// ---------------------------------------------------------------- parameter validation / factory

class ControllerParamsTest : public ::testing::Test {
 protected:
  Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  std::string errorOf(const ControllerConfig& c) {
    const auto r = makeControllerParams(sv1, c);
    return r ? std::string("<ok>") : r.error().message;
  }
};

TEST_F(ControllerParamsTest, BroadcastsScalarsAndDefaults) {
  ControllerConfig c;
  c.law = ControlLaw::kPSatIDPoly;
  c.kp = VectorX::Constant(1, 1.5);
  c.kd = VectorX::Constant(1, 0.6);
  c.ki = v3(0.2, 0.3, 0.4);
  c.p = 3;
  const auto p = makeControllerParams(sv1, c).value();
  EXPECT_TRUE(compareMatrices(p.kp, Vector3::Constant(1.5), 0.0));
  EXPECT_TRUE(compareMatrices(p.kd, Vector3::Constant(0.6), 0.0));
  EXPECT_TRUE(compareMatrices(p.ki, v3(0.2, 0.3, 0.4), 0.0));
  EXPECT_TRUE(compareMatrices(p.saturation_scale, Vector3::Ones(), 0.0));
  EXPECT_TRUE(compareMatrices(p.deadband, Vector3::Zero(), 0.0));
  EXPECT_TRUE(std::isinf(p.integral_limit[0]));
  EXPECT_EQ(p.saturation, SaturationKind::kPolynomial);
  EXPECT_EQ(p.p, 3);
  EXPECT_TRUE(p.gravity_compensation);
  EXPECT_FALSE(p.elasticity_compensation);
}

TEST_F(ControllerParamsTest, ErrorsNameGainCoordinateAndValue) {
  ControllerConfig c;
  c.law = ControlLaw::kPid;
  c.kp = VectorX::Constant(1, 1.0);
  c.kd = v3(0.1, -0.5, 0.1);
  c.ki = VectorX::Constant(1, 0.1);
  EXPECT_EQ(errorOf(c), "pid: kd[S1.dy] = -0.5: expected a finite value >= 0");
  c.kd = VectorX::Constant(1, 0.1);
  c.kp = (VectorX(2) << 1.0, 2.0).finished();
  EXPECT_EQ(errorOf(c),
            "pid: kp has 2 entries: expected 1 (broadcast) or 3 (the actuated coordinates S1.dx, "
            "S1.dy, S1.dL)");
  c.kp = VectorX::Constant(1, 0.0);
  EXPECT_EQ(errorOf(c), "pid: kp[S1.dx] = 0: expected a finite value > 0");
  c.kp = VectorX::Constant(1, 1.0);
  c.ki.resize(0);
  EXPECT_NE(errorOf(c).find("ki has 0 entries"), std::string::npos) << errorOf(c);
  c.ki = VectorX::Constant(1, std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(errorOf(c).find("ki[S1.dx] = nan"), std::string::npos) << errorOf(c);
  c.ki = VectorX::Constant(1, 0.1);
  c.anti_windup = AntiWindup::kClamp;
  EXPECT_EQ(errorOf(c), "pid: integral_limit is required when anti-windup is enabled");
  c.integral_limit = VectorX::Constant(1, -1.0);
  EXPECT_NE(errorOf(c).find("integral_limit[S1.dx] = -1"), std::string::npos) << errorOf(c);
  c.integral_limit = VectorX::Constant(1, std::numeric_limits<double>::infinity());
  EXPECT_EQ(errorOf(c), "<ok>");
  c.deadband = v3(0.0, 0.0, -1e-3);
  EXPECT_NE(errorOf(c).find("deadband[S1.dL] = -0.001"), std::string::npos) << errorOf(c);
  c.deadband.resize(0);
  c.saturation_scale = VectorX::Constant(1, 0.0);
  EXPECT_NE(errorOf(c).find("saturation_scale[S1.dx] = 0"), std::string::npos) << errorOf(c);
  c.saturation_scale.resize(0);
  c.law = ControlLaw::kPSatIDPoly;
  c.p = 0;
  EXPECT_EQ(errorOf(c), "psatid-poly: p = 0: expected an integer >= 1");
  c.law = ControlLaw::kPd;  // ki and p are ignored by PD
  c.ki.resize(0);
  EXPECT_EQ(errorOf(c), "<ok>");
}

TEST(ControllerFactory, ParsesNamesAndGains) {
  const Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  const auto p = makeController(sv1, "psatid-poly", "kp=1.5,kd=0.6,ki=0.2,p=2").value();
  EXPECT_EQ(p.law, ControlLaw::kPSatIDPoly);
  EXPECT_TRUE(compareMatrices(p.kp, Vector3::Constant(1.5), 0.0));
  EXPECT_TRUE(compareMatrices(p.kd, Vector3::Constant(0.6), 0.0));
  EXPECT_TRUE(compareMatrices(p.ki, Vector3::Constant(0.2), 0.0));
  EXPECT_EQ(p.p, 2);
  const auto q = makeController(sv1, "pdplus", " kp = 1:2:300 , kd=0.1 ").value();
  EXPECT_TRUE(compareMatrices(q.kp, v3(1, 2, 300), 0.0));
  EXPECT_TRUE(q.gravity_compensation && q.elasticity_compensation);
  for (const char* name : {"pd", "pid", "pdplus", "pidplus", "psatid-tanh", "psatid-poly"}) {
    const auto law = parseControlLaw(name).value();
    EXPECT_STREQ(toString(law), name);
    const std::string gains = hasIntegral(law) ? "kp=1,kd=1,ki=1" : "kp=1,kd=1";
    EXPECT_TRUE(makeController(sv1, name, gains)) << name;
  }
  ControllerConfig base;
  base.deadband = VectorX::Constant(1, 0.01);
  EXPECT_DOUBLE_EQ(makeController(sv1, "pd", "kp=1,kd=1", base)->deadband[2], 0.01);
}

TEST(ControllerFactory, ClearErrors) {
  const Model sv1 = buildModel(softshape::testing::sampleSv1()).value();
  const auto err = [&](const char* name, const char* gains) {
    const auto r = makeController(sv1, name, gains);
    return r ? std::string("<ok>") : r.error().message;
  };
  EXPECT_EQ(err("pdd", "kp=1,kd=1"),
            "controller 'pdd' is unknown: expected one of pd pid pdplus pidplus psatid-tanh "
            "psatid-poly");
  EXPECT_EQ(err("pd", "kp=1,kd=1,kx=3"), "gains: unknown key 'kx': expected kp, kd, ki or p");
  EXPECT_EQ(err("pd", "kp=abc,kd=1"), "gains: kp = 'abc': 'abc' is not a finite number");
  EXPECT_EQ(err("pd", "kp=1,kd=1,kp=2"), "gains: key 'kp' given twice");
  EXPECT_EQ(err("pd", "kp=1,,kd=1"), "gains 'kp=1,,kd=1': token '' is not of the form key=value");
  EXPECT_EQ(err("pd", "kp=1"), "pd: missing gain kd");
  EXPECT_EQ(err("pd", "kd=1"), "pd: missing gain kp");
  EXPECT_EQ(err("pid", "kp=1,kd=1"), "pid: missing gain ki");
  EXPECT_EQ(err("pd", "kp=1,kd=1,ki=1"),
            "pd: gain ki is not used by this controller (no integral action)");
  EXPECT_EQ(err("pid", "kp=1,kd=1,ki=1,p=2"), "pid: p is only used by psatid-poly");
  EXPECT_EQ(err("psatid-poly", "kp=1,kd=1,ki=1,p=2.5"),
            "gains: p = '2.5': expected an integer in [1, 1000]");
  EXPECT_EQ(err("psatid-poly", "kp=1,kd=1,ki=1,p=0"),
            "gains: p = '0': expected an integer in [1, 1000]");
  EXPECT_EQ(err("pd", "kp=1:2,kd=1"),
            "pd: kp has 2 entries: expected 1 (broadcast) or 3 (the actuated coordinates S1.dx, "
            "S1.dy, S1.dL)");
  EXPECT_EQ(err("pd", "kp=-1,kd=1"), "pd: kp[S1.dx] = -1: expected a finite value > 0");
  EXPECT_EQ(err("pd", "kp=1,kd=1:inf:1"), "gains: kd = '1:inf:1': 'inf' is not a finite number");
}

}  // namespace
}  // namespace softshape::control
