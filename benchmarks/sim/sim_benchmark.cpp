// Simulation speed (simulated time / wall time) of a 10 s closed-loop SV2 run with a 100 Hz hold
// and a PD on the actuated coordinates (τ = Kp(q̄ − q) − Kd q̇ as generalised force, Kp = 2 K,
// Kd = 0.05 K), per integrator, with the largest deviation of q from a CVODE rtol 1e-10 run as a
// counter. The run is the one closed loop (loop::ClosedLoop on a loop::SimBackend, torque path).
#include <benchmark/benchmark.h>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/sim/integrator.hpp"

#include "sample_robots.hpp"

namespace {

using namespace softshape;
using namespace softshape::sim;

constexpr double kDuration = 10.0;

const Model& sv2() {
  static const Model m = buildModel(softshape::testing::sampleSv2()).value();
  return m;
}

struct RunResult {
  MatrixX q;
  IntegratorStats stats;
};

RunResult runPd(IntegratorKind kind, const IntegratorOptions& options) {
  const Model& m = sv2();
  // Target for S1 (Δx, Δy, δL) = q indices 0, 1, 2 of SV2 (its actuated coordinates).
  control::ControllerConfig config;
  config.law = control::ControlLaw::kPd;
  config.kp.resize(m.numActuated());
  config.kd.resize(m.numActuated());
  for (int a = 0; a < m.numActuated(); ++a) {
    const double k = m.stiffness[m.actuated_indices[static_cast<std::size_t>(a)]];
    config.kp[a] = 2.0 * k;
    config.kd[a] = 0.05 * k;
  }
  const auto params = control::makeControllerParams(m, config).value();
  const auto reference =
      control::SetpointReference::create(m, {{(VectorX(3) << 0.4, -0.3, 0.003).finished(), 1e9}})
          .value();
  loop::LoopOptions lo;
  lo.path = loop::ControlPath::kTorque;
  lo.period = 0.01;
  lo.duration = kDuration;
  auto closed_loop = loop::ClosedLoop::create(m, params, reference, lo).value();
  loop::SimBackendOptions bo;
  bo.integrator = kind;
  bo.integrator_options = options;
  auto backend = loop::SimBackend::create(m, bo).value();
  const loop::LoopResult res = closed_loop.run(*backend);
  RunResult r;
  if (res.status != loop::LoopStatus::kCompleted) return r;
  const runlog::Table& log = closed_loop.log();
  const auto layout = runlog::standardLayout(m).value();
  r.q.resize(log.rows, m.nq);
  for (int row = 0; row < log.rows; ++row) {
    for (int k = 0; k < m.nq; ++k) r.q(row, k) = log.at(row, layout.q[static_cast<std::size_t>(k)]);
  }
  r.stats = backend->integrator().stats();
  return r;
}

const MatrixX& reference() {
  static const MatrixX ref = [] {
    IntegratorOptions o;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    return runPd(IntegratorKind::kCvode, o).q;
  }();
  return ref;
}

void runBenchmark(benchmark::State& state, IntegratorKind kind, IntegratorOptions options) {
  const MatrixX& ref = reference();
  RunResult r;
  for (auto _ : state) {
    r = runPd(kind, options);
    benchmark::DoNotOptimize(r.q.data());
  }
  if (r.q.rows() != ref.rows()) {
    state.SkipWithError("integration failed");
    return;
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(kDuration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["max_dev"] = (r.q - ref).cwiseAbs().maxCoeff();
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["rejected"] = static_cast<double>(r.stats.rejected_steps);
  state.counters["rhs_per_hold"] = static_cast<double>(r.stats.rhs_evals) / (kDuration / 0.01);
  state.counters["jac_evals"] = static_cast<double>(r.stats.jacobian_evals);
  state.counters["lu"] = static_cast<double>(r.stats.factorizations);
}

IntegratorOptions tol(double rtol, double atol) {
  IntegratorOptions o;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}
IntegratorOptions step(double dt) {
  IntegratorOptions o;
  o.fixed_step = dt;
  return o;
}

void BM_SimSv2Pd_RosenbrockDefault(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock, {});
}
void BM_SimSv2Pd_RosenbrockRtol3e5(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock, tol(3e-5, 3e-8));
}
void BM_SimSv2Pd_RosenbrockRtol1e4(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock, tol(1e-4, 1e-7));
}
void BM_SimSv2Pd_SdirkDefault(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kSdirk, {});
}
void BM_SimSv2Pd_SdirkRtol1e4(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kSdirk, tol(1e-4, 1e-7));
}
void BM_SimSv2Pd_CvodeRtol1e5(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kCvode, {});
}
void BM_SimSv2Pd_CvodeRtol1e3(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kCvode, tol(1e-3, 1e-6));
}
void BM_SimSv2Pd_Rk4Dt1e4(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRk4, step(1e-4));
}
void BM_SimSv2Pd_ImplicitEulerDt1e3(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kImplicitEuler, step(1e-3));
}

BENCHMARK(BM_SimSv2Pd_RosenbrockDefault)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_RosenbrockRtol3e5)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_RosenbrockRtol1e4)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_SdirkDefault)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_SdirkRtol1e4)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_CvodeRtol1e5)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_CvodeRtol1e3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_ImplicitEulerDt1e3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_Rk4Dt1e4)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
