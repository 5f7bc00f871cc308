#include <cstring>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sstream>

#include "softshape/sim/sensors.hpp"
#include "softshape/sim/zoh_loop.hpp"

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
  ZeroOrderHoldLoop loop(plant, *integ, LoopOptions{duration, 0.01});
  std::vector<double> e;
  const auto res = loop.run(bentState(m), [&](double, const State& x, Input&) {
    e.push_back(probe.energy(x));
    return true;
  });
  EXPECT_EQ(res.status, LoopStatus::kCompleted);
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

/// A closed loop through a noisy IMU model: the commanded tension depends on the measurement.
struct NoisyController final : TickHandler {
  NoisyController(const Model& m, std::uint64_t seed) : model(m), data(m), imu({}, seed) {}
  bool onTick(double t, const State& x, Input& u) override {
    const Quaternion q = segmentTipOrientation(model, data, x.head(model.nq), 0);
    const Quaternion meas = imu.measure(t, q);
    tilt = 2.0 * std::atan2(meas.vec().head<2>().norm(), std::abs(meas.w()));
    u.tension.setConstant(1.0);
    u.tension[0] += 5.0 * (0.2 - tilt);  // may go negative: the plant clamps
    return true;
  }
  std::vector<std::string> extraColumnNames() const override { return {"tilt_meas"}; }
  void extraColumns(std::span<double> out) const override { out[0] = tilt; }
  const Model& model;
  Data data;
  ImuModel imu;
  double tilt{0.0};
};

TickLog closedLoop(std::uint64_t seed) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kSdirk, plant.stateSize());
  ZeroOrderHoldLoop loop(plant, *integ, LoopOptions{0.3, 0.01});
  NoisyController c(m, seed);
  EXPECT_EQ(loop.run(State::Zero(2 * m.nq), c).status, LoopStatus::kCompleted);
  return loop.log();
}

TEST(SimLoop, SameSeedGivesABitIdenticalLog) {
  const TickLog a = closedLoop(42);
  const TickLog b = closedLoop(42);
  const TickLog c = closedLoop(43);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)), 0);
  ASSERT_EQ(a.values.size(), c.values.size());
  EXPECT_NE(std::memcmp(a.values.data(), c.values.data(), a.values.size() * sizeof(double)), 0);
  EXPECT_EQ(a.rows, 31);
  EXPECT_GE(a.column("tilt_meas"), 0);
}

TEST(SimLoop, LogRecordsTicksAndClampedTensions) {
  const Model m = sv1();
  Plant plant(m);
  auto integ = makeIntegrator(IntegratorKind::kSdirk, plant.stateSize());
  ZeroOrderHoldLoop loop(plant, *integ, LoopOptions{0.05, 0.01});
  const auto res = loop.run(State::Zero(2 * m.nq), [](double t, const State&, Input& u) {
    u.tension << -1.0, 2.0, 0.0, 3.0;
    return t < 0.025;  // stop at the third tick
  });
  EXPECT_EQ(res.status, LoopStatus::kStoppedByHandler);
  const TickLog& log = loop.log();
  ASSERT_EQ(log.rows, 4);
  EXPECT_DOUBLE_EQ(log.at(3, log.column("t")), 0.03);
  EXPECT_EQ(log.at(1, log.column("F_cmd1")), -1.0);
  EXPECT_EQ(log.at(1, log.column("F1")), 0.0);
  EXPECT_EQ(log.at(1, log.column("F4")), 3.0);
  // The pull shortens S1: δL decreases from 0.
  EXPECT_LT(log.at(3, log.column(m.coordinateName(m.segments[0].q_index[2]))), 0.0);

  std::ostringstream os;
  writeLogCsv(os, log, LogMetadata{"sv1-test", "sdirk", 42, "0.1.0", R"({"controller":"none"})"});
  std::istringstream is(os.str());
  std::string line;
  std::getline(is, line);
  ASSERT_EQ(line.rfind("# ", 0), 0u);
  const auto meta = nlohmann::json::parse(line.substr(2));
  EXPECT_EQ(meta["robot"], "sv1-test");
  EXPECT_EQ(meta["integrator"], "sdirk");
  EXPECT_EQ(meta["seed"], 42);
  EXPECT_EQ(meta["version"], "0.1.0");
  EXPECT_EQ(meta["controller"], "none");
  std::getline(is, line);
  EXPECT_EQ(line.rfind("t,", 0), 0u);
  int rows = 0;
  while (std::getline(is, line)) {
    std::istringstream ls(line);
    std::string cell;
    int c = 0;
    while (std::getline(ls, cell, ',')) {
      EXPECT_EQ(std::strtod(cell.c_str(), nullptr), log.at(rows, c));  // exact round trip
      ++c;
    }
    EXPECT_EQ(c, log.numColumns());
    ++rows;
  }
  EXPECT_EQ(rows, 4);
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
