// The plant under a zero-order hold of a fixed input (driven directly with Integrator::advance):
// energy decay and conservation, tension clamping; the sensor models. The closed-loop tests
// (determinism through noisy sensors, integrators under a PD) are in tests/loop.
#include <gtest/gtest.h>

#include "softshape/sim/sensors.hpp"

#include "sim_test_support.hpp"

namespace softshape::sim {
namespace {

using namespace testing_support;

/// Energy at every tick of a free run.
std::vector<double> energyPerTick(const Model& m,
                                  IntegratorKind kind,
                                  IntegratorOptions o,
                                  double duration) {
  Plant plant(m);
  Plant probe(m);
  auto integ = makeIntegrator(kind, plant.stateSize(), o);
  std::vector<double> e;
  State x = bentState(m);
  EXPECT_TRUE(holdRun(plant, *integ, x, duration, 0.01, [&](int, double, const State& xk, Input&) {
    e.push_back(probe.energy(xk));
  }));
  return e;
}

TEST(SimLoop, EnergyDecaysMonotonicallyWithDampingAndNoInput) {
  for (const Model& m : {sv1(), sv2()}) {
    for (const auto kind : {IntegratorKind::kSdirk, IntegratorKind::kCvode}) {
      const auto e = energyPerTick(m, kind, {}, 1.0);
      ASSERT_EQ(e.size(), 101u);
      for (std::size_t k = 1; k < e.size(); ++k) {
        ASSERT_LT(e[k], e[k - 1]) << m.name << " " << integratorName(kind) << " tick " << k;
      }
      EXPECT_LT(e.back(), e.front() - 1e-4);
    }
  }
}

TEST(SimLoop, Rk4ConservesEnergyWithoutDampingAndTheDriftShrinksLikeDt4) {
  Model m = sv2();
  m.damping.setZero();
  for (auto& s : m.segments) s.damping.setZero();
  auto drift = [&](double dt) {
    IntegratorOptions o;
    o.fixed_step = dt;
    const auto e = energyPerTick(m, IntegratorKind::kRk4, o, 0.3);
    double d = 0.0;
    for (const double ek : e) d = std::max(d, std::abs(ek - e.front()));
    return d / std::abs(e.front());
  };
  const double d1 = drift(1e-3);
  const double d2 = drift(5e-4);
  EXPECT_LT(d1, 1e-3);
  EXPECT_LT(d2, d1 / 10.0);  // ≥ dt⁴-like: 16× nominally
  // With damping the same run loses energy: the zero-damping copy is really undamped.
  const auto damped = energyPerTick(sv2(), IntegratorKind::kRk4, {}, 0.3);
  EXPECT_GT(std::abs(damped.back() - damped.front()) / std::abs(damped.front()), 100 * d2);
}

TEST(SimLoop, HeldTensionsAreClampedAndPullTheSegment) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kSdirk, plant.stateSize());
  State x = State::Zero(2 * m.nq);
  std::vector<double> t_tick, f1_cmd, f1, f4, dl;
  ASSERT_TRUE(holdRun(plant, *integ, x, 0.03, 0.01, [&](int, double t, const State& xk, Input& u) {
    u.tension.resize(4);
    u.tension << -1.0, 2.0, 0.0, 3.0;
    plant.setInput(u);
    t_tick.push_back(t);
    f1_cmd.push_back(u.tension[0]);
    f1.push_back(plant.heldTension()[0]);
    f4.push_back(plant.heldTension()[3]);
    dl.push_back(xk[m.segments[0].q_index[2]]);
  }));
  ASSERT_EQ(t_tick.size(), 4u);
  EXPECT_DOUBLE_EQ(t_tick[3], 0.03);
  EXPECT_EQ(f1_cmd[1], -1.0);
  EXPECT_EQ(f1[1], 0.0);  // tendons never push: the plant clamps
  EXPECT_EQ(f4[1], 3.0);
  // The pull shortens S1: δL decreases from 0.
  EXPECT_LT(dl[3], 0.0);
}

TEST(SimSensors, ImuSampleAndHoldAtTheFusionRate) {
  ImuModelOptions o;
  ImuModel imu(o, 5);
  const Quaternion q0 = Quaternion::Identity();
  const Quaternion a = imu.measure(0.0, q0);
  const Quaternion b = imu.measure(0.004, Quaternion(Eigen::AngleAxisd(0.5, Vector3::UnitX())));
  EXPECT_EQ(a.coeffs(), b.coeffs());  // held
  EXPECT_EQ(imu.numSamples(), 1);
  const Quaternion c = imu.measure(0.01, q0);
  EXPECT_NE(a.coeffs(), c.coeffs());
  EXPECT_EQ(imu.numSamples(), 2);
}

TEST(SimSensors, ImuNoiseHasTheStatedSpreadAndBiasIsConstant) {
  ImuModelOptions o;
  o.noise_std = 0.01;
  o.bias_std = 0.0;
  o.drift_std = 0.0;
  ImuModel imu(o, 11);
  const Quaternion q_true(Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()));
  double sum2 = 0.0;
  const int n = 3000;
  for (int k = 0; k < n; ++k) {
    const Quaternion m = imu.measure(0.01 * k, q_true);
    const Eigen::AngleAxisd err(q_true.conjugate() * m);
    sum2 += err.angle() * err.angle();
  }
  // E|noise|² = 3σ².
  EXPECT_NEAR(std::sqrt(sum2 / n), std::sqrt(3.0) * 0.01, 0.001);

  ImuModelOptions ob;
  ob.noise_std = 0.0;
  ob.drift_std = 0.0;
  ob.bias_std = 0.02;
  ImuModel biased(ob, 3);
  const Quaternion m1 = biased.measure(0.0, q_true);
  const Quaternion m2 = biased.measure(1.0, q_true);
  EXPECT_TRUE(m1.coeffs().isApprox(m2.coeffs(), 1e-14));
  EXPECT_NEAR(Eigen::AngleAxisd(q_true.conjugate() * m1).angle(), biased.bias().norm(), 1e-12);
  EXPECT_GT(biased.bias().norm(), 0.0);
}

TEST(SimSensors, EncoderHas4096CountsPerRevolution) {
  EncoderModel enc;
  EXPECT_EQ(enc.counts(2.0 * 3.14159265358979323846), 4096);
  EXPECT_EQ(enc.counts(-3.14159265358979323846), -2048);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> dist(-20.0, 20.0);
  for (int i = 0; i < 1000; ++i) {
    const double a = dist(rng);
    EXPECT_LE(std::abs(enc.measure(a) - a), 0.5 * enc.resolution() + 1e-12);
  }
}

}  // namespace
}  // namespace softshape::sim
