// Simulation speed (simulated time / wall time) of a 10 s closed-loop SV2 run with a 100 Hz hold
// and a PD on the actuated coordinates (τ = Kp(q̄ − q) − Kd q̇ as generalised force, Kp = 2 K,
// Kd = 0.05 K), per integrator, with the largest deviation of q from a CVODE rtol 1e-10 run as a
// counter. The run is the one closed loop (loop::ClosedLoop on a loop::SimBackend, torque path).
// With MuJoCo (SOFTSHAPE_HAVE_MUJOCO) the same program times MuJoCo's mj_forward and a 10 s PD
// closed loop on rigid-link stand-ins for SV2 (mujoco_peer.hpp) beside softshape's forward
// dynamics and closed loop, so the ratios come from one run: --benchmark_filter=Peer.
#include <benchmark/benchmark.h>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/loop/closed_loop.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/sim/integrator.hpp"

#include "sample_robots.hpp"
#ifdef SOFTSHAPE_HAVE_MUJOCO
#include "mujoco_peer.hpp"
#endif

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
void BM_SimSv2Pd_RosenbrockRtol1e3(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock, tol(1e-3, 1e-6));
}
void BM_SimSv2Pd_Rosenbrock2Rtol1e4(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock2, tol(1e-4, 1e-7));
}
void BM_SimSv2Pd_Rosenbrock2Rtol1e3(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock2, tol(1e-3, 1e-6));
}
void BM_SimSv2Pd_Rosenbrock2Rtol1e2(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock2, tol(1e-2, 1e-5));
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
BENCHMARK(BM_SimSv2Pd_RosenbrockRtol1e3)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_Rosenbrock2Rtol1e4)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_Rosenbrock2Rtol1e3)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_Rosenbrock2Rtol1e2)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_SdirkDefault)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_SdirkRtol1e4)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SimSv2Pd_CvodeRtol1e5)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_CvodeRtol1e3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_ImplicitEulerDt1e3)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_SimSv2Pd_Rk4Dt1e4)->Unit(benchmark::kMillisecond)->Iterations(1);

// --- Side by side with MuJoCo (same program, same run) -------------------------------------------

/// softshape's forward dynamics at a bent, moving state (as dynamics_benchmark).
void peerForwardDynamics(benchmark::State& state, const RobotDescription& robot) {
  const Model m = buildModel(robot).value();
  Data data(m);
  VectorX q = VectorX::LinSpaced(m.nq, 0.3, -0.2);
  for (int k = 0; k < m.nq; ++k) {
    if (!m.isAngle(k)) q[k] *= 0.01;
  }
  const VectorX v = VectorX::LinSpaced(m.nq, -0.5, 0.4);
  const VectorX tau = VectorX::Constant(m.nq, 0.1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(forwardDynamics(m, data, q, v, tau).data());
  }
  state.counters["dof"] = m.nq;
}
void BM_Peer_SoftshapeForwardSv2(benchmark::State& s) {
  peerForwardDynamics(s, softshape::testing::sampleSv2());
}
void BM_Peer_SoftshapeForward20Segments(benchmark::State& s) {
  peerForwardDynamics(s, softshape::testing::sampleChain(20));
}
void BM_Peer_SoftshapeClosedLoopSv2(benchmark::State& s) {
  runBenchmark(s, IntegratorKind::kRosenbrock, {});
}
BENCHMARK(BM_Peer_SoftshapeForwardSv2);
BENCHMARK(BM_Peer_SoftshapeForward20Segments);
BENCHMARK(BM_Peer_SoftshapeClosedLoopSv2)->Unit(benchmark::kMillisecond)->Iterations(5);

#ifdef SOFTSHAPE_HAVE_MUJOCO
/// mj_forward at a bent, moving state (qpos of hinges 0.3 … −0.2 rad, ball joints tilted).
void mujocoForward(benchmark::State& state, const std::string& xml) {
  const bench::MjModelPtr model = bench::mjCompile(xml);
  const bench::MjDataPtr data(mj_makeData(model.get()));
  mj_resetData(model.get(), data.get());
  for (int j = 0; j < model->njnt; ++j) {
    const int a = model->jnt_qposadr[j];
    const int v = model->jnt_dofadr[j];
    const double angle = 0.3 - 0.5 * j / std::max(1, model->njnt - 1);
    if (model->jnt_type[j] == mjJNT_BALL) {
      data->qpos[a] = std::cos(0.5 * angle);
      data->qpos[a + 1] = std::sin(0.5 * angle);
      data->qvel[v] = -0.5;
    } else {
      data->qpos[a] = angle;
      data->qvel[v] = -0.5;
    }
  }
  for (auto _ : state) {
    mj_forward(model.get(), data.get());
    benchmark::DoNotOptimize(data->qacc);
  }
  state.counters["dof"] = model->nv;
}
void BM_Peer_MujocoForwardHinge6(benchmark::State& s) {
  mujocoForward(s, bench::mjHinge6("Euler", 0.005));
}
void BM_Peer_MujocoForwardBall2(benchmark::State& s) {
  mujocoForward(s, bench::mjBall2());
}
void BM_Peer_MujocoForwardBall20(benchmark::State& s) {
  mujocoForward(s, bench::mjBallChain(20));
}

/// 10 s of the hinge6 model under a 100 Hz PD on S1's four hinges (the targets of runPd's
/// (0.4, −0.3) bend split over the two links, Kp = 2K, Kd = 0.05K per joint, as generalised
/// force in qfrc_applied), mj_step at `timestep` within each hold.
void mujocoClosedLoop(benchmark::State& state, const char* integrator, double timestep) {
  const bench::MjModelPtr model = bench::mjCompile(bench::mjHinge6(integrator, timestep));
  const bench::MjDataPtr data(mj_makeData(model.get()));
  constexpr double kHold = 0.01;
  const int steps_per_hold = static_cast<int>(std::lround(kHold / timestep));
  const double target[4] = {0.2, -0.15, 0.2, -0.15};
  constexpr double kJoint = 2 * 3.385;
  for (auto _ : state) {
    mj_resetData(model.get(), data.get());
    for (int hold = 0; hold < static_cast<int>(kDuration / kHold); ++hold) {
      for (int j = 0; j < 4; ++j) {
        data->qfrc_applied[j] =
            2.0 * kJoint * (target[j] - data->qpos[j]) - 0.05 * kJoint * data->qvel[j];
      }
      for (int k = 0; k < steps_per_hold; ++k) mj_step(model.get(), data.get());
    }
    benchmark::DoNotOptimize(data->qpos);
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(kDuration, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_Peer_MujocoClosedLoopHinge6Euler5ms(benchmark::State& s) {
  mujocoClosedLoop(s, "Euler", 0.005);
}
void BM_Peer_MujocoClosedLoopHinge6Implicit5ms(benchmark::State& s) {
  mujocoClosedLoop(s, "implicit", 0.005);
}
BENCHMARK(BM_Peer_MujocoForwardHinge6);
BENCHMARK(BM_Peer_MujocoForwardBall2);
BENCHMARK(BM_Peer_MujocoForwardBall20);
BENCHMARK(BM_Peer_MujocoClosedLoopHinge6Euler5ms)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_Peer_MujocoClosedLoopHinge6Implicit5ms)->Unit(benchmark::kMillisecond)->Iterations(5);
#endif

}  // namespace

BENCHMARK_MAIN();
