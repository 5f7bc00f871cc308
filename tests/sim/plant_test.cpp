#include "softshape/sim/plant.hpp"

#include <gtest/gtest.h>
#include <random>

#include "softshape/actuation/motor_current.hpp"

#include "sim_test_support.hpp"
#include "softshape_testing.hpp"

namespace softshape::sim {
namespace {

using testing_support::bentState;
using testing_support::sv1;
using testing_support::sv2;

/// ∂(rhs)/∂x by central differences (step 1e-6) at x, with the plant's current input.
MatrixX rhsFiniteDifferences(Plant& plant, const State& x) {
  return softshape::testing::finiteDifferenceJacobian(
      [&](const Eigen::VectorXd& y) {
        VectorX f(y.size());
        plant.rhs(y, f);
        return f;
      },
      x,
      1e-6);
}

TEST(SimPlant, CurrentIsQuantisedToTheLsbAndClamped) {
  const Model model = sv1();
  const MotorModel& m = model.motors[0];  // 2.69 mA/LSB, 648 LSB, 2.6 N·m/A, 10 mm spool
  ASSERT_EQ(m.direction, 1);
  EXPECT_EQ(deviceCurrentToLsb(m, 0.1), 37);  // 0.1 / 2.69e-3 = 37.17
  EXPECT_EQ(deviceCurrentToLsb(m, (37 + 0.4) * 2.69e-3), 37);
  EXPECT_EQ(deviceCurrentToLsb(m, (37 + 0.6) * 2.69e-3), 38);
  EXPECT_EQ(deviceCurrentToLsb(m, 5.0), 648);
  EXPECT_EQ(deviceCurrentToLsb(m, -5.0), -648);
  EXPECT_DOUBLE_EQ(tendonTensionFromDeviceCurrent(m, 0.1), 37 * 2.69e-3 * 2.6 / 0.01);
  EXPECT_DOUBLE_EQ(tendonTensionFromDeviceCurrent(m, 10.0), 648 * 2.69e-3 * 2.6 / 0.01);
  EXPECT_EQ(tendonTensionFromDeviceCurrent(m, -0.5), 0.0);  // unwinding: slack tendon
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> dist(0.0, 1.7);
  for (int i = 0; i < 1000; ++i) {
    const double current = dist(rng);
    const double f = tendonTensionFromDeviceCurrent(m, current);
    const double f_exact = current * m.torque_constant / m.spool_radius;
    EXPECT_LE(std::abs(f - f_exact),
              0.5 * m.current_unit * m.torque_constant / m.spool_radius + 1e-12);
  }
}

TEST(SimPlant, MotorDirectionIsTheOnlySignBetweenDeviceCurrentAndTension) {
  // Motor 1 winds its tendon with negative device current; tendon j is driven by motor 3 − j.
  RobotDescription d = sv2().description;
  for (int j = 0; j < 4; ++j) d.tendons[static_cast<std::size_t>(j)].motor = 3 - j;
  d.motors[1].direction = -1;
  const Model model = buildModel(d).value();
  Plant plant(model);
  Input u = Input::zero(model);
  u.mode = TensionCommand::kCurrent;
  u.current_a << 0.1, -0.1, 0.2, 0.0;  // per motor, device frame [A]
  plant.setInput(u);
  const double per_a = model.motors[0].torque_constant / model.motors[0].spool_radius;
  EXPECT_NEAR(plant.heldTension()[3], 37 * 2.69e-3 * per_a, 1e-12);  // motor 0 → tendon 3
  EXPECT_NEAR(plant.heldTension()[2], 37 * 2.69e-3 * per_a, 1e-12);  // motor 1, reversed
  EXPECT_NEAR(plant.heldTension()[1], 74 * 2.69e-3 * per_a, 1e-12);  // motor 2 → tendon 1
  EXPECT_EQ(plant.heldTension()[0], 0.0);
  u.current_a << 0.0, 0.1, 0.0, 0.0;  // motor 1 unwinds: slack
  plant.setInput(u);
  EXPECT_EQ(plant.heldTension()[2], 0.0);
  // The control side's conversion is the inverse of the plant's: tension → LSB → tension.
  const CurrentConverter converter(model);
  Eigen::VectorXi lsb(4);
  CurrentReport report;
  const Eigen::Vector4d tensions(3.0, 5.0, 7.0, 11.0);
  (void)converter.tensionsToCurrents(tensions, lsb, report);
  for (int k = 0; k < 4; ++k)
    u.current_a[k] = currentLsbToDeviceCurrent(model.motors[static_cast<std::size_t>(k)], lsb[k]);
  plant.setInput(u);
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR(plant.heldTension()[j], tensions[j], 0.5 * tensionPerLsb(model.motors[0]) + 1e-12);
}

TEST(SimPlant, TendonsNeverPush) {
  const Model model = sv1();
  Plant plant(model);
  ASSERT_EQ(plant.numTendons(), 4);
  Input u = Input::zero(model);
  u.tension << -3.0, 2.0, -1.0, 0.5;
  plant.setInput(u);
  EXPECT_TRUE(
      softshape::testing::compareMatrices(plant.heldTension(), Eigen::Vector4d(0, 2, 0, 0.5), 0));
  const State x = bentState(model);
  const VectorX tau = plant.generalizedForce(x);
  EXPECT_TRUE(softshape::testing::compareMatrices(
      tau, model.tendon_jacobian * Eigen::Vector4d(0, 2, 0, 0.5), 1e-15));
  // Currents: negative current → no tension.
  u.mode = TensionCommand::kCurrent;
  u.current_a << -0.3, 0.2, 0.0, -1e-3;
  plant.setInput(u);
  EXPECT_EQ(plant.heldTension()[0], 0.0);
  EXPECT_DOUBLE_EQ(plant.heldTension()[1], tendonTensionFromDeviceCurrent(model.motors[1], 0.2));
  EXPECT_EQ(plant.heldTension()[3], 0.0);
}

TEST(SimPlant, TorqueSpeedLineBoundsTheTensionOfARetractingTendon) {
  const Model model = sv1();
  Plant plant(model);  // the real motor by default
  ASSERT_TRUE(plant.options().speed_limit);
  Input u = Input::zero(model);
  u.tension.setConstant(5.0);
  plant.setInput(u);
  const MotorModel& m = model.motors[0];
  const double s0 = m.spool_radius * m.speed_limit;  // no-load tendon speed [m/s]
  const double f_stall = m.stall_torque / m.spool_radius;
  State x = bentState(model);
  // Pure shortening δL̇ < 0: every tendon retracts at −δL̇ (column entry −1).
  const int dl = model.segments[0].q_index[2];
  x[model.nq + dl] = -0.5 * s0;  // the line allows 170 N: 5 N passes
  (void)plant.generalizedForce(x);
  EXPECT_TRUE(softshape::testing::compareMatrices(plant.appliedTension(), u.tension, 0));
  EXPECT_EQ(plant.speedLimitedTendons(), 0);
  x[model.nq + dl] = -(1.0 - 2.5 / f_stall) * s0;  // the line allows 2.5 N
  (void)plant.generalizedForce(x);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(plant.appliedTension()[j], 2.5, 1e-9);
  EXPECT_EQ(plant.speedLimitedTendons(), 4);
  x[model.nq + dl] = -s0;
  (void)plant.generalizedForce(x);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(plant.appliedTension()[j], 0.0, 1e-12);
  x[model.nq + dl] = -2.0 * s0;
  (void)plant.generalizedForce(x);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(plant.appliedTension()[j], 0.0);
  // Lengthening is not limited.
  x[model.nq + dl] = 3.0 * s0;
  (void)plant.generalizedForce(x);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(plant.appliedTension()[j], 5.0);
  EXPECT_EQ(plant.speedLimitedTendons(), 0);
  // The ideal actuator: no line.
  PlantOptions ideal;
  ideal.speed_limit = false;
  ideal.torque_limit = false;
  Plant ideal_plant(model, ideal);
  ideal_plant.setInput(u);
  x[model.nq + dl] = -2.0 * s0;
  (void)ideal_plant.generalizedForce(x);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(ideal_plant.appliedTension()[j], 5.0);
}

TEST(SimPlant, ATensionDemandBeyondStallIsCappedAtTheStallTorque) {
  const Model model = sv1();
  const MotorModel& m = model.motors[0];
  const double f_stall = m.stall_torque / m.spool_radius;  // 340 N
  Plant plant(model);
  Input u = Input::zero(model);
  u.tension << 450.0, 100.0, 340.0, 1000.0;
  plant.setInput(u);
  EXPECT_DOUBLE_EQ(plant.heldTension()[0], f_stall);
  EXPECT_DOUBLE_EQ(plant.heldTension()[1], 100.0);
  EXPECT_DOUBLE_EQ(plant.heldTension()[2], 340.0);
  EXPECT_DOUBLE_EQ(plant.heldTension()[3], f_stall);
  EXPECT_EQ(plant.torqueLimitedTendons(), 2);
  // Current commands: the device's Current Limit (648 LSB = 1.74 A) would give 453 N; the motor
  // gives its stall torque.
  u.mode = TensionCommand::kCurrent;
  u.current_a << 5.0, 1.0, 0.0, 0.0;
  plant.setInput(u);
  EXPECT_GT(tendonTensionFromDeviceCurrent(m, 5.0), 450.0);
  EXPECT_DOUBLE_EQ(plant.heldTension()[0], f_stall);
  EXPECT_DOUBLE_EQ(plant.heldTension()[1], tendonTensionFromDeviceCurrent(m, 1.0));
  EXPECT_EQ(plant.torqueLimitedTendons(), 1);
  // Ideal actuator: the device limit only.
  PlantOptions ideal;
  ideal.torque_limit = false;
  ideal.speed_limit = false;
  Plant ideal_plant(model, ideal);
  ideal_plant.setInput(u);
  EXPECT_DOUBLE_EQ(ideal_plant.heldTension()[0], tendonTensionFromDeviceCurrent(m, 5.0));
  EXPECT_EQ(ideal_plant.torqueLimitedTendons(), 0);
}

TEST(SimPlant, ATendonDoesNotRetractFasterThanTheNoLoadSpeed) {
  // The stall tension on T1 alone bends S1 fast: ideally T1 retracts at ≈ 0.1 m/s within 0.1 s;
  // the real motor keeps it below r·ω₀ = 31.4 mm/s.
  const Model model = sv1();
  const MotorModel& m = model.motors[0];
  const double s0 = m.spool_radius * m.speed_limit;
  const auto peakSpeed = [&](PlantOptions options) {
    Plant plant(model, options);
    auto integ = makeIntegrator(IntegratorKind::kRosenbrock, plant.stateSize());
    State x = State::Zero(plant.stateSize());
    double peak = 0.0;
    const bool ok = testing_support::holdRun(
        plant, *integ, x, 0.1, 0.01, [&](int, double, const State& xs, Input& u) {
          u.tension.setZero();
          u.tension[0] = 340.0;
          peak = std::max(peak, model.tendon_jacobian.col(0).dot(xs.tail(model.nq)));
        });
    EXPECT_TRUE(ok);
    return peak;
  };
  PlantOptions ideal;
  ideal.speed_limit = false;
  ideal.torque_limit = false;
  EXPECT_GT(peakSpeed(ideal), 2.0 * s0);
  const double real = peakSpeed(PlantOptions{});
  EXPECT_LT(real, s0);
  EXPECT_GT(real, 0.5 * s0);
}

TEST(SimPlant, JacobianMatchesFiniteDifferencesOfTheRhs) {
  const Model model = sv2();
  Plant plant(model);
  Input u = Input::zero(model);
  u.tension << 1.0, 2.0, 0.5, 3.0;
  plant.setInput(u);
  State x = bentState(model);
  for (int k = 0; k < model.nq; ++k) x[model.nq + k] = 0.1 * (k + 1);
  MatrixX jac(plant.stateSize(), plant.stateSize());
  plant.jacobian(x, jac);
  const MatrixX fd = rhsFiniteDifferences(plant, x);
  EXPECT_TRUE(
      softshape::testing::compareMatrices(jac, fd, 1e-4 * (1.0 + fd.cwiseAbs().maxCoeff())));
  EXPECT_EQ(jac.topLeftCorner(model.nq, model.nq).cwiseAbs().maxCoeff(), 0.0);
}

// While tendons retract on the torque–speed line the tension depends on q̇ (slope −τ_stall /
// (r² ω₀), ≈ −1.1e4 N/(m/s) for the XH430 on a 10 mm spool): both Jacobians carry that term, and
// without it the velocity block would be off by far more than the tolerance.
TEST(SimPlant, JacobiansIncludeTheTorqueSpeedLineWhereItBinds) {
  const Model model = sv1();
  Plant plant(model);
  Input u = Input::zero(model);
  u.tension.setConstant(5.0);
  plant.setInput(u);
  const MotorModel& m = model.motors[0];
  const double s0 = m.spool_radius * m.speed_limit;
  const double f_stall = m.stall_torque / m.spool_radius;
  State x = bentState(model);
  // Shortening so that the line allows 2.5 N (< the 5 N held): all four tendons on the slope,
  // plus a bending rate that spreads their speeds (all still on the sloped part).
  const int dl = model.segments[0].q_index[2];
  x[model.nq + dl] = -(1.0 - 2.5 / f_stall) * s0;
  x[model.nq + model.segments[0].q_index[0]] = 1e-4;
  (void)plant.generalizedForce(x);
  ASSERT_EQ(plant.speedLimitedTendons(), 4);
  const MatrixX fd = rhsFiniteDifferences(plant, x);
  const MatrixX fd_block = fd.bottomRightCorner(model.nq, model.nq);
  MatrixX jac(plant.stateSize(), plant.stateSize());
  plant.jacobian(x, jac);
  MatrixX block(model.nq, model.nq);
  plant.velocityJacobian(x, block);
  {
    const softshape::testing::AllocationCounter counter;
    plant.velocityJacobian(x, block);
    plant.jacobian(x, jac);
    EXPECT_EQ(counter.count(), 0u);
  }
  const double scale = 1.0 + fd_block.cwiseAbs().maxCoeff();
  EXPECT_TRUE(softshape::testing::compareMatrices(block, fd_block, 1e-5 * scale));
  EXPECT_TRUE(
      softshape::testing::compareMatrices(jac, fd, 1e-4 * (1.0 + fd.cwiseAbs().maxCoeff())));
  // The line's term is most of the block here: the plant without the line differs by far more.
  PlantOptions no_line;
  no_line.speed_limit = false;
  Plant free_plant(model, no_line);
  free_plant.setInput(u);
  MatrixX free_block(model.nq, model.nq);
  free_plant.velocityJacobian(x, free_block);
  EXPECT_GT((free_block - fd_block).cwiseAbs().maxCoeff(), 1e3 * 1e-5 * scale);
}

// The exact stiff block alone (what the Rosenbrock refreshes) matches central differences of the
// rhs in q̇ and the block of jacobian(), and evaluating either allocates nothing.
TEST(SimPlant, VelocityJacobianIsTheVelocityBlockOfTheJacobian) {
  const Model model = sv2();
  Plant plant(model);
  State x = bentState(model);
  for (int k = 0; k < model.nq; ++k) x[model.nq + k] = -0.2 * (k + 1);
  MatrixX jac(plant.stateSize(), plant.stateSize());
  plant.jacobian(x, jac);
  MatrixX block(model.nq, model.nq);
  plant.velocityJacobian(x, block);  // warm-up
  {
    const softshape::testing::AllocationCounter counter;
    plant.velocityJacobian(x, block);
    plant.jacobian(x, jac);
    EXPECT_EQ(counter.count(), 0u);
  }
  const MatrixX fd = rhsFiniteDifferences(plant, x);
  const MatrixX fd_block = fd.bottomRightCorner(model.nq, model.nq);
  EXPECT_TRUE(softshape::testing::compareMatrices(
      block, fd_block, 1e-6 * (1.0 + fd_block.cwiseAbs().maxCoeff())));
  EXPECT_TRUE(softshape::testing::compareMatrices(
      block, jac.bottomRightCorner(model.nq, model.nq), 1e-12 * jac.cwiseAbs().maxCoeff()));
}

}  // namespace
}  // namespace softshape::sim
