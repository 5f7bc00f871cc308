// Per-tick costs of the actuation and sensing stages for SV2 (target for the whole control tick:
// ≤ 5 µs, docs/performance.md): tendon allocation, tension → current conversion, and the
// ShapeEstimator tick.
#include <benchmark/benchmark.h>
#include <random>

#include "softshape/actuation/motor_current.hpp"
#include "softshape/actuation/tendon_allocator.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/sensing/shape_estimator.hpp"

#include "actuation_test_robots.hpp"

namespace softshape {
namespace {

Model sv2() {
  return buildModel(testing::sampleSv2WithDevices()).value();
}

std::vector<Vector3> randomTaus(std::size_t n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> bend(-0.4, 0.4);
  std::uniform_real_distribution<double> elong(-30.0, 0.0);
  std::vector<Vector3> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(bend(rng), bend(rng), elong(rng));
  return out;
}

void BM_AllocateSv2(benchmark::State& state) {
  TendonAllocator alloc(sv2());
  const auto taus = randomTaus(1024);
  VectorX F(4);
  AllocationReport report;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(alloc.allocate(taus[i++ & 1023], F, report));
    benchmark::DoNotOptimize(F.data());
  }
}
BENCHMARK(BM_AllocateSv2);

void BM_AllocateGeneralPentagon(benchmark::State& state) {
  TendonAllocator alloc(
      buildModel(testing::segmentWithTendons(testing::polygonOffsets(5, 0.02, 0.3), 0.5)).value());
  const auto taus = randomTaus(1024);
  VectorX F(5);
  AllocationReport report;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(alloc.allocate(taus[i++ & 1023], F, report));
    benchmark::DoNotOptimize(F.data());
  }
}
BENCHMARK(BM_AllocateGeneralPentagon);

void BM_AllocateAndCurrentsSv2(benchmark::State& state) {
  const Model model = sv2();
  TendonAllocator alloc(model);
  CurrentConverter conv(model);
  const auto taus = randomTaus(1024);
  VectorX F(4);
  Eigen::VectorXi lsb(4);
  AllocationReport report;
  CurrentReport current_report;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(alloc.allocate(taus[i++ & 1023], F, report));
    benchmark::DoNotOptimize(conv.tensionsToCurrents(F, lsb, current_report));
    benchmark::DoNotOptimize(lsb.data());
  }
}
BENCHMARK(BM_AllocateAndCurrentsSv2);

void BM_EstimatorTickSv2(benchmark::State& state) {
  const Model model = sv2();
  Data data(model);
  ShapeEstimator estimator(model);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> bend(-0.5, 0.5);
  std::vector<SensorMeasurement> samples;
  for (int k = 0; k < 256; ++k) {
    VectorX q(model.nq);
    q << bend(rng), bend(rng), 0.001 * bend(rng), bend(rng), bend(rng);
    forwardKinematics(model, data, q);
    SensorMeasurement m(model);
    for (int j = 0; j < 2; ++j) {
      const Quaternion qq(data.segment_tip[static_cast<std::size_t>(j)].linear());
      m.imu_quaternions.col(j) << qq.w(), qq.x(), qq.y(), qq.z();
    }
    estimator.encoders().motorAnglesFromConfiguration(q, m.motor_angles);
    samples.push_back(m);
  }
  VectorX q_est(model.nq), qd(model.nq);
  double t = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    SensorMeasurement& m = samples[i++ & 255];
    t += 0.01;
    m.time = t;
    m.imu_time.setConstant(t);
    benchmark::DoNotOptimize(estimator.update(m, q_est, qd));
    benchmark::DoNotOptimize(qd.data());
  }
}
BENCHMARK(BM_EstimatorTickSv2);

}  // namespace
}  // namespace softshape

BENCHMARK_MAIN();
