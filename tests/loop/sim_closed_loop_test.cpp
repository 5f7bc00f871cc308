// The simulator in closed loop, through loop::ClosedLoop on a loop::SimBackend: the integrators
// under a PD (generalised force, torque path) against CVODE, the Rosenbrock integrator's steps
// per hold, and bit-identical logs for a seed through noisy IMU models (stack path).
#include <cstring>
#include <gtest/gtest.h>
#include <memory>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"

#include "sample_robots.hpp"

namespace softshape::loop {
namespace {

Model sv2() {
  return buildModel(softshape::testing::sampleSv2()).value();
}

sim::IntegratorOptions cvodeReference() {
  sim::IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

/// SV2 (S1 actuated) under τ_a,k = 2 K_k (q̄_k − q_k) − 0.05 K_k q̇_k on the actuated coordinates
/// (the "pd" law with per-coordinate gains, torque path), from rest at q = 0 towards q̄ = (0.4,
/// −0.3, 0.003), 100 Hz hold.
struct PdRun {
  explicit PdRun(double duration) : model(sv2()) {
    EXPECT_EQ(model.numActuated(), 3);
    EXPECT_EQ(model.actuated_indices, (std::vector<int>{0, 1, 2}));
    params = control::makeController(model, "pd", "kp=1,kd=1").value();
    for (int i = 0; i < 3; ++i) {
      params.kp[i] = 2.0 * model.stiffness[i];
      params.kd[i] = 0.05 * model.stiffness[i];
    }
    reference.emplace(
        control::SetpointReference::create(
            model, {control::Setpoint{(VectorX(3) << 0.4, -0.3, 0.003).finished(), 1e9}})
            .value());
    options.path = ControlPath::kTorque;
    options.period = 0.01;
    options.duration = duration;
  }
  ClosedLoop makeLoop() const {
    auto l = ClosedLoop::create(model, params, *reference, options);
    EXPECT_TRUE(l) << (l ? "" : l.error().message);
    return std::move(*l);
  }
  std::unique_ptr<SimBackend> makeBackend(sim::IntegratorKind kind,
                                          const sim::IntegratorOptions& o) const {
    SimBackendOptions bo;
    bo.integrator = kind;
    bo.integrator_options = o;
    auto b = SimBackend::create(model, bo);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    return std::move(*b);
  }
  Model model;
  control::ControllerParams params;
  std::optional<control::SetpointReference> reference;
  LoopOptions options;
};

/// q (columns q_<c>) at every tick of a 1 s PD run.
MatrixX pdRun(sim::IntegratorKind kind, const sim::IntegratorOptions& o) {
  const PdRun setup(1.0);
  ClosedLoop loop = setup.makeLoop();
  auto backend = setup.makeBackend(kind, o);
  const LoopResult res = loop.run(*backend);
  EXPECT_EQ(res.status, LoopStatus::kCompleted) << res.message;
  const runlog::Table& log = loop.log();
  const auto ids = runlog::coordinateIds(setup.model);
  MatrixX q(log.rows, setup.model.nq);
  for (int k = 0; k < setup.model.nq; ++k) {
    const int c = log.column("q_" + ids[static_cast<std::size_t>(k)]);
    EXPECT_GE(c, 0);
    for (int r = 0; r < q.rows(); ++r) q(r, k) = log.at(r, c);
  }
  return q;
}

TEST(SimIntegrators, ClosedLoopPdAgreesWithCvode) {
  const MatrixX ref = pdRun(sim::IntegratorKind::kCvode, cvodeReference());
  ASSERT_EQ(ref.rows(), 101);
  EXPECT_GT(ref.row(ref.rows() - 1).head(2).cwiseAbs().minCoeff(), 0.1);  // it moved
  EXPECT_LE((pdRun(sim::IntegratorKind::kSdirk, {}) - ref).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LE((pdRun(sim::IntegratorKind::kRosenbrock, {}) - ref).cwiseAbs().maxCoeff(), 1e-5);
  sim::IntegratorOptions rk4;
  rk4.fixed_step = 1e-4;
  EXPECT_LE((pdRun(sim::IntegratorKind::kRk4, rk4) - ref).cwiseAbs().maxCoeff(), 1e-7);
  sim::IntegratorOptions ie;
  ie.fixed_step = 1e-3;
  EXPECT_LE((pdRun(sim::IntegratorKind::kImplicitEuler, ie) - ref).cwiseAbs().maxCoeff(), 2e-3);
}

/// Accepted + rejected steps in each hold of a 3 s PD run (entry k: the holds before tick k, so
/// entry 0 is 0); the integrator's statistics of the run into *stats. The ticks are paced here
/// (ClosedLoop::begin / tick / SimBackend::advance) to read the statistics at every tick.
std::vector<long> stepsPerHold(sim::IntegratorKind kind, sim::IntegratorStats* stats = nullptr) {
  const PdRun setup(3.0);
  ClosedLoop loop = setup.makeLoop();
  auto backend = setup.makeBackend(kind, {});
  EXPECT_TRUE(loop.begin(*backend));
  LoopResult result;
  std::vector<long> steps;
  long before = 0;
  const std::int64_t n = loop.numTicks();
  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * setup.options.period;
    const sim::IntegratorStats& s = backend->integrator().stats();
    const long now = s.steps + s.rejected_steps;
    steps.push_back(now - before);
    before = now;
    const StageStatus st = loop.tick(*backend, t, result);
    EXPECT_NE(st, StageStatus::kFailed) << result.message;
    if (k + 1 == n) break;
    EXPECT_NE(backend->advance(t, static_cast<double>(k + 1) * setup.options.period),
              StageStatus::kFailed)
        << backend->failureMessage();
  }
  loop.end(*backend);
  EXPECT_EQ(result.status, LoopStatus::kCompleted) << result.message;
  if (stats != nullptr) *stats = backend->integrator().stats();
  return steps;
}

TEST(SimRosenbrock, OneStepPerHoldOnceTheTransientIsOver) {
  const std::vector<long> steps = stepsPerHold(sim::IntegratorKind::kRosenbrock);
  ASSERT_EQ(steps.size(), 301u);
  for (std::size_t k = 200; k < steps.size(); ++k) EXPECT_EQ(steps[k], 1) << k;
  long total = 0;
  for (const long s : steps) total += s;
  EXPECT_LT(total, 3 * 300);
}

// The first step of a hold starts at the input's jump; it has its own step-size memory, so it is
// not tried at the end-of-hold size and rejected (twice per hold of the transient without it).
TEST(SimRosenbrock, FirstStepsOfHoldsAreRarelyRejected) {
  sim::IntegratorStats stats;
  const std::vector<long> steps = stepsPerHold(sim::IntegratorKind::kRosenbrock, &stats);
  ASSERT_EQ(steps.size(), 301u);
  // 300 holds: 74 rejections, all in the first 0.5 s (one memory for every step: 174)
  EXPECT_LT(stats.rejected_steps, 100) << stats.rejected_steps;
}

/// A 0.3 s stack-path run of SV1 through noisy IMU models (the estimate, hence the commanded
/// tensions, depends on the measurement) with the given seed.
runlog::Table noisyRun(std::uint64_t seed) {
  const Model m = buildModel(loadRobot("sv1").value()).value();
  const auto params = control::makeController(m, "pd", "kp=10,kd=1").value();
  const auto reference =
      control::SetpointReference::create(
          m, {control::Setpoint{(VectorX(3) << 0.2, 0.0, -0.002).finished(), 1e9}})
          .value();
  LoopOptions lo;
  lo.path = ControlPath::kStack;
  lo.period = 0.01;
  lo.duration = 0.3;
  auto loop = ClosedLoop::create(m, params, reference, lo);
  EXPECT_TRUE(loop) << (loop ? "" : loop.error().message);
  if (!loop) return {};
  SimBackendOptions bo;
  bo.integrator = sim::IntegratorKind::kSdirk;
  bo.imu = {0.002, 0.0, 0.0, 100.0};
  bo.seed = seed;
  auto backend = SimBackend::create(m, bo);
  EXPECT_TRUE(backend) << (backend ? "" : backend.error().message);
  if (!backend) return {};
  const LoopResult r = loop->run(**backend);
  EXPECT_EQ(r.status, LoopStatus::kCompleted) << r.message;
  return loop->log();
}

TEST(SimLoop, SameSeedGivesABitIdenticalLog) {
  const runlog::Table a = noisyRun(42);
  const runlog::Table b = noisyRun(42);
  const runlog::Table c = noisyRun(43);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)), 0);
  ASSERT_EQ(a.values.size(), c.values.size());
  EXPECT_NE(std::memcmp(a.values.data(), c.values.data(), a.values.size() * sizeof(double)), 0);
  EXPECT_EQ(a.rows, 31);
  EXPECT_GE(a.column("q_est_S1_dx"), 0);  // the measurement-derived estimate is logged
}

}  // namespace
}  // namespace softshape::loop
