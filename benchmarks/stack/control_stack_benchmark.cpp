// One whole control tick of SV2 (sensing → controller → allocation → currents), the rig's hot path.
// Run: build/release/benchmarks/stack/control_stack_benchmark
#include <benchmark/benchmark.h>

#include "softshape/control/control_stack.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::control {
namespace {

void BM_ControlStackTick(benchmark::State& state, const char* law, const char* gains) {
  const Model model = buildModel(loadRobot("sv2").value()).value();
  auto params = makeController(model, law, gains).value();
  auto reference =
      SetpointReference::create(
          model, {Setpoint{VectorX(Eigen::Vector2d(0.3, 0.0)), 10.0}}, TargetSpace::kPassive)
          .value();
  auto stack = ControlStack::create(model, params, std::move(reference)).value();
  SensorMeasurement m = stack.makeMeasurement();
  ControlOutput out = stack.makeOutput();
  Data data(model);
  VectorX q(5);
  q << 0.3, -0.05, -0.002, 0.25, 0.02;
  forwardKinematics(model, data, q);
  for (int i = 0; i < 2; ++i) {
    const Quaternion Q(data.segment_tip[static_cast<std::size_t>(i)].linear());
    m.imu_quaternions.col(i) = Eigen::Vector4d(Q.w(), Q.x(), Q.y(), Q.z());
  }
  stack.estimator().encoders().motorAnglesFromConfiguration(q, m.motor_angles);
  double t = 0.0;
  for (auto _ : state) {
    t += 0.01;
    m.time = t;
    m.imu_time.setConstant(t);
    benchmark::DoNotOptimize(stack.tick(m, out));
  }
}
BENCHMARK_CAPTURE(BM_ControlStackTick, pd, "pd", "kp=2.4,kd=0.5");
BENCHMARK_CAPTURE(BM_ControlStackTick, pidplus, "pidplus", "kp=10,kd=1,ki=5");
BENCHMARK_CAPTURE(BM_ControlStackTick, psatid_poly, "psatid-poly", "kp=15,kd=1,ki=6,p=2");

}  // namespace
}  // namespace softshape::control

BENCHMARK_MAIN();
