// Forward kinematics, dynamics terms (M, C matrix or C q̇ only, G, K, D) and forward dynamics for
// SV1, SV2 and N-segment chains. Run: build/release/benchmarks/dynamics/dynamics_benchmark
#include <benchmark/benchmark.h>
#include <string>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/kinematics/kinematics.hpp"

#include "sample_robots.hpp"

namespace softshape {
namespace {

RobotDescription robotFor(int64_t id) {
  if (id == -1) return testing::sampleSv1();
  if (id == -2) return testing::sampleSv2();
  return testing::sampleChain(static_cast<int>(id));
}

struct Setup {
  Model model;
  Data data;
  VectorX q, v, tau;
  explicit Setup(int64_t id)
      : model(buildModel(robotFor(id)).value()),
        data(model),
        q(VectorX::LinSpaced(model.nq, 0.3, -0.2)),
        v(VectorX::LinSpaced(model.nq, -0.5, 0.4)),
        tau(VectorX::Constant(model.nq, 0.1)) {
    for (int k = 0; k < model.nq; ++k) {
      if (!model.isAngle(k)) q[k] *= 0.01;
    }
  }
};

void label(benchmark::State& state, const std::string& suffix = "") {
  const auto id = state.range(0);
  state.SetLabel((id == -1 ? "SV1" : id == -2 ? "SV2" : std::to_string(id) + " segments") + suffix);
}

void BM_ForwardKinematics(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    forwardKinematics(s.model, s.data, s.q, s.v);
    benchmark::DoNotOptimize(s.data.segment_tip.back());
  }
  label(state);
}

void BM_DynamicsTerms(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    computeDynamicsTerms(s.model, s.data, s.q, s.v);
    benchmark::DoNotOptimize(s.data.C.data());
  }
  label(state);
}

// M, C q̇ (bias accelerations, no C matrix), G, Kq, Dq̇: what forwardDynamics evaluates.
void BM_DynamicsTermsCqdot(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    computeDynamicsTerms(s.model, s.data, s.q, s.v, CoriolisTerms::kProduct);
    benchmark::DoNotOptimize(s.data.Cv.data());
  }
  label(state);
}

void BM_ForwardDynamics(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(forwardDynamics(s.model, s.data, s.q, s.v, s.tau).data());
  }
  label(state);
}

void BM_Gravity(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(computeGravity(s.model, s.data, s.q).data());
  }
  label(state);
}

// τ by the recursive Newton–Euler pass in double (rnea.hpp), against inverseDynamics.
void BM_InverseDynamicsRecursive(benchmark::State& state) {
  Setup s(state.range(0));
  VectorX tau(s.model.nq);
  for (auto _ : state) {
    inverseDynamicsRecursive(s.model, s.q, s.v, s.tau, tau);
    benchmark::DoNotOptimize(tau.data());
  }
  label(state);
}

void BM_InverseDynamics(benchmark::State& state) {
  Setup s(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(inverseDynamics(s.model, s.data, s.q, s.v, s.tau).data());
  }
  label(state);
}

// ∂τ/∂q alone (dual numbers, eight directions a pass).
void BM_InverseDynamicsPositionDerivative(benchmark::State& state) {
  Setup s(state.range(0));
  MatrixX dq(s.model.nq, s.model.nq);
  MatrixX none(0, 0);
  for (auto _ : state) {
    inverseDynamicsDerivatives(s.model, s.q, s.v, s.tau, dq, none, none);
    benchmark::DoNotOptimize(dq.data());
  }
  label(state);
}

// ∂q̈/∂q and ∂q̈/∂q̇: range(1) = 0 analytic, 1 central differences.
void BM_ForwardDynamicsJacobians(benchmark::State& state) {
  Setup s(state.range(0));
  const auto method =
      state.range(1) == 0 ? DerivativeMethod::kAnalytic : DerivativeMethod::kCentralDifferences;
  MatrixX dq(s.model.nq, s.model.nq);
  MatrixX dv(s.model.nq, s.model.nq);
  for (auto _ : state) {
    forwardDynamicsJacobians(s.model, s.data, s.q, s.v, s.tau, dq, dv, method);
    benchmark::DoNotOptimize(dq.data());
  }
  label(state, state.range(1) == 0 ? ", analytic" : ", central differences");
}

#define SOFTSHAPE_ROBOTS Arg(-1)->Arg(-2)->Arg(1)->Arg(2)->Arg(5)->Arg(10)->Arg(20)
BENCHMARK(BM_ForwardKinematics)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_DynamicsTerms)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_DynamicsTermsCqdot)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_ForwardDynamics)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_Gravity)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_InverseDynamics)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_InverseDynamicsRecursive)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_InverseDynamicsPositionDerivative)->SOFTSHAPE_ROBOTS;
BENCHMARK(BM_ForwardDynamicsJacobians)->ArgsProduct({{-1, -2, 1, 2, 5, 10, 20}, {0, 1}});

}  // namespace
}  // namespace softshape

BENCHMARK_MAIN();
