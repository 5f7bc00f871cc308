#include "softshape/control/control_stack.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/robot_file.hpp"

#include "softshape_testing.hpp"

namespace softshape::control {
namespace {

using softshape::testing::compareMatrices;

struct StackFixture {
  Model model = buildModel(loadRobot("sv2").value()).value();
  Data data{model};

  ControlStack make(const std::string& law, const std::string& gains) {
    auto params = makeController(model, law, gains).value();
    auto reference =
        SetpointReference::create(
            model, {Setpoint{VectorX(Eigen::Vector2d(0.3, 0.0)), 5.0}}, TargetSpace::kPassive)
            .value();
    return ControlStack::create(model, params, std::move(reference)).value();
  }

  // What the rig's sensors would report for configuration q with nominal calibration: IMU world
  // orientation = tip orientation (identity mounts, world = base), motor angles from tendon
  // lengths.
  void measure(ControlStack& stack, const VectorX& q, double t, SensorMeasurement& m) {
    forwardKinematics(model, data, q);
    for (int i = 0; i < static_cast<int>(model.imus.size()); ++i) {
      const int seg = model.imus[static_cast<std::size_t>(i)].segment;
      const Quaternion Q(data.segment_tip[static_cast<std::size_t>(seg)].linear() *
                         model.imus[static_cast<std::size_t>(i)].mount.toRotationMatrix());
      m.imu_quaternions.col(i) = Eigen::Vector4d(Q.w(), Q.x(), Q.y(), Q.z());
      m.imu_time[i] = t;
    }
    stack.estimator().encoders().motorAnglesFromConfiguration(q, m.motor_angles);
    m.time = t;
  }
};

TEST(ControlStack, TickEstimatesShapeAndProducesConsistentCommands) {
  StackFixture f;
  auto stack = f.make("pidplus", "kp=10,kd=1,ki=5");
  ASSERT_TRUE(stack.estimator()
                  .encoders()
                  .calibrate(VectorX::Zero(stack.estimator().encoders().numMotors()))
                  .isOk());
  SensorMeasurement m = stack.makeMeasurement();
  ControlOutput out = stack.makeOutput();
  VectorX q(5);
  q << 0.1, -0.05, -0.001, 0.2, 0.02;
  for (int k = 0; k < 3; ++k) {
    f.measure(stack, q, 0.01 * k, m);
    const TickStatus status = stack.tick(m, out);
    EXPECT_NE(status, TickStatus::kUnusable);
  }
  EXPECT_TRUE(compareMatrices(out.q, q, 1e-9));
  EXPECT_TRUE(compareMatrices(out.qdot, VectorX::Zero(5), 1e-6));
  // the reference in force is the underactuated solution for q̄_u = (0.3, 0)
  EXPECT_TRUE(compareMatrices(out.q_bar_a, stack.reference().actuated(0), 0.0));
  // tensions are non-negative (≥ pretension) and realise τ_a unless the δL demand was saturated
  for (Index j = 0; j < out.tensions.size(); ++j) EXPECT_GE(out.tensions[j], 0.5 - 1e-12);
  if (out.allocation_status == AllocationStatus::kOk) {
    EXPECT_LT(out.allocation.residual, 1e-9);
  }
  // currents: each motor's LSB within ½ LSB of the tension it must produce
  for (int j = 0; j < 4; ++j) {
    const auto& motor = f.model.motors[static_cast<std::size_t>(j)];
    const double lsb =
        out.tensions[j] * motor.spool_radius / motor.torque_constant / motor.current_unit;
    EXPECT_NEAR(out.current_lsb[j] * motor.direction, lsb, 0.5 + 1e-9);
  }
}

TEST(ControlStack, TickDoesNotAllocate) {
  StackFixture f;
  auto stack = f.make("psatid-poly", "kp=10,kd=1,ki=5,p=2");
  SensorMeasurement m = stack.makeMeasurement();
  ControlOutput out = stack.makeOutput();
  VectorX q(5);
  q << 0.1, 0.0, 0.0, 0.1, 0.0;
  f.measure(stack, q, 0.0, m);
  (void)stack.tick(m, out);
  m.time = 0.01;
  const softshape::testing::AllocationCounter counter;
  for (int k = 2; k < 50; ++k) {
    m.time = 0.01 * k;
    m.imu_time.setConstant(m.time);
    (void)stack.tick(m, out);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(ControlStack, NonFiniteSensorDataNeverProducesNonFiniteCommands) {
  StackFixture f;
  auto stack = f.make("pdplus", "kp=5,kd=0.5");
  SensorMeasurement m = stack.makeMeasurement();
  ControlOutput out = stack.makeOutput();
  f.measure(stack, VectorX::Zero(5), 0.0, m);
  (void)stack.tick(m, out);
  m.time = 0.01;
  m.imu_quaternions(0, 1) = std::nan("");
  m.motor_angles[2] = std::numeric_limits<double>::infinity();
  const TickStatus status = stack.tick(m, out);
  EXPECT_NE(status, TickStatus::kOk);
  EXPECT_TRUE(out.tau_a.allFinite());
  EXPECT_TRUE(out.tensions.allFinite());
  for (Index j = 0; j < out.current_lsb.size(); ++j) EXPECT_LE(std::abs(out.current_lsb[j]), 648);
}

TEST(ControlStack, RejectsControllerBuiltForAnotherRobot) {
  StackFixture f;
  const Model sv1 = buildModel(loadRobot("sv1").value()).value();
  auto params = makeController(sv1, "pd", "kp=1,kd=0.1").value();
  auto reference = SetpointReference::create(f.model, {Setpoint{VectorX::Zero(3), 1.0}}).value();
  // sv1 and sv2 both have 3 actuated coordinates: the stack accepts; a 2-segment fully actuated
  // controller would not. Build a mismatched params by hand:
  params.num_actuated = 2;
  const auto stack = ControlStack::create(f.model, params, std::move(reference));
  ASSERT_FALSE(stack.hasValue());
  EXPECT_NE(stack.error().message.find("actuated coordinates"), std::string::npos);
}

}  // namespace
}  // namespace softshape::control
