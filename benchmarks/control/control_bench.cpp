// Controller tick cost (compute() only: laws + G_a(q) where used) for SV1 and SV2.
#include <benchmark/benchmark.h>

#include "softshape/control/controller.hpp"

#include "sample_robots.hpp"

namespace {

using namespace softshape;
using namespace softshape::control;

void BM_ControlTick(benchmark::State& bench, bool sv2, const char* name, const char* gains) {
  const Model model =
      buildModel(sv2 ? softshape::testing::sampleSv2() : softshape::testing::sampleSv1()).value();
  const ControllerParams params = makeController(model, name, gains).value();
  Data data(model);
  ControllerState state(model);
  VectorX q = VectorX::Constant(model.nq, 0.1);
  VectorX qdot = VectorX::Constant(model.nq, 0.01);
  const VectorX q_bar_a = VectorX::Constant(model.numActuated(), 0.2);
  VectorX tau(model.numActuated());
  for (auto _ : bench) {
    const ControlStatus status = compute(model, data, params, state, q, qdot, q_bar_a, 0.01, tau);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(tau.data());
    benchmark::ClobberMemory();
  }
}

BENCHMARK_CAPTURE(BM_ControlTick, sv1_pd, false, "pd", "kp=10,kd=0.5");
BENCHMARK_CAPTURE(BM_ControlTick, sv1_pidplus, false, "pidplus", "kp=10,kd=0.5,ki=20");
BENCHMARK_CAPTURE(BM_ControlTick, sv2_pd, true, "pd", "kp=10,kd=0.5");
BENCHMARK_CAPTURE(BM_ControlTick, sv2_pidplus, true, "pidplus", "kp=10,kd=0.5,ki=20");
BENCHMARK_CAPTURE(BM_ControlTick, sv2_psatid_poly, true, "psatid-poly", "kp=10,kd=0.5,ki=20,p=2");

}  // namespace

BENCHMARK_MAIN();
