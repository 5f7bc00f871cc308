#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/actuation/motor_current.hpp"

#include "actuation_test_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

MotorModel xh430() {
  MotorModel m;
  m.spool_radius = 0.01;
  m.torque_constant = 2.6;
  m.current_unit = 2.69e-3;
  m.current_limit = 648;
  m.direction = 1;
  return m;
}

TEST(MotorCurrent, GoldenValue) {
  // 10 N on a 10 mm spool = 0.1 N·m; / 2.6 N·m/A = 38.46 mA; / 2.69 mA = 14.30 → 14 LSB.
  std::int32_t lsb = 0;
  EXPECT_EQ(tensionToCurrentLsb(xh430(), 10.0, lsb), CurrentStatus::kOk);
  EXPECT_EQ(lsb, 14);
  EXPECT_DOUBLE_EQ(currentLsbToAmpere(xh430(), 14), 14 * 2.69e-3);
  EXPECT_DOUBLE_EQ(currentLsbToTension(xh430(), 14), 14 * 2.69e-3 * 2.6 / 0.01);
  EXPECT_DOUBLE_EQ(tensionToTorque(xh430(), 10.0), 0.1);
  EXPECT_DOUBLE_EQ(currentLsbToTorque(xh430(), 14), 14 * 2.69e-3 * 2.6);
  MotorModel reversed = xh430();
  reversed.direction = -1;
  EXPECT_EQ(tensionToCurrentLsb(reversed, 10.0, lsb), CurrentStatus::kOk);
  EXPECT_EQ(lsb, -14);
  EXPECT_DOUBLE_EQ(currentLsbToTension(reversed, -14), currentLsbToTension(xh430(), 14));
}

TEST(MotorCurrent, RoundTripWithinHalfLsbInTorque) {
  std::mt19937_64 rng(41);
  for (int direction : {1, -1}) {
    MotorModel m = xh430();
    m.direction = direction;
    const double limit_tension = m.current_limit * tensionPerLsb(m);
    std::uniform_real_distribution<double> tension(-limit_tension, limit_tension);
    const double half_lsb_torque = 0.5 * m.current_unit * m.torque_constant;
    for (int i = 0; i < 20000; ++i) {
      const double F = tension(rng);
      std::int32_t lsb = 0;
      ASSERT_EQ(tensionToCurrentLsb(m, F, lsb), CurrentStatus::kOk);
      EXPECT_EQ(lsb >= 0 ? 1 : -1, F * direction >= 0 || lsb == 0 ? 1 : -1);
      const double back = currentLsbToTension(m, lsb);
      ASSERT_LE(std::abs(back - F) * m.spool_radius, half_lsb_torque * (1 + 1e-12)) << F;
      // The command is the nearest level: its neighbours are farther.
      const double up = currentLsbToTension(m, lsb + 1);
      const double down = currentLsbToTension(m, lsb - 1);
      ASSERT_LE(std::abs(back - F), std::abs(up - F) + 1e-12);
      ASSERT_LE(std::abs(back - F), std::abs(down - F) + 1e-12);
    }
  }
}

TEST(MotorCurrent, ClampsToLimitAndRejectsNaN) {
  MotorModel m = xh430();
  std::int32_t lsb = 0;
  EXPECT_EQ(tensionToCurrentLsb(m, 1e4, lsb), CurrentStatus::kClamped);
  EXPECT_EQ(lsb, 648);
  EXPECT_EQ(tensionToCurrentLsb(m, -1e4, lsb), CurrentStatus::kClamped);
  EXPECT_EQ(lsb, -648);
  m.direction = -1;
  EXPECT_EQ(tensionToCurrentLsb(m, 1e30, lsb), CurrentStatus::kClamped);
  EXPECT_EQ(lsb, -648);
  const double at_limit = 648 * tensionPerLsb(m);
  EXPECT_EQ(tensionToCurrentLsb(m, at_limit, lsb), CurrentStatus::kOk);
  EXPECT_EQ(lsb, -648);
  EXPECT_EQ(tensionToCurrentLsb(m, std::numeric_limits<double>::infinity(), lsb),
            CurrentStatus::kInvalid);
  EXPECT_EQ(lsb, 0);
}

TEST(CurrentConverter, MapsTendonsToTheirMotors) {
  RobotDescription d = testing::sampleSv2WithDevices();
  // Tendon j drives motor 3 − j; motor 1 spins the other way.
  for (int j = 0; j < 4; ++j) d.tendons[static_cast<std::size_t>(j)].motor = 3 - j;
  d.motors[1].direction = -1;
  const Model model = buildModel(d).value();
  CurrentConverter conv(model);
  EXPECT_EQ(conv.numMotors(), 4);
  EXPECT_EQ(conv.motorOfTendon(0), 3);
  const Eigen::Vector4d F(1.0, 2.0, 3.0, 500.0);
  Eigen::VectorXi lsb(4);
  CurrentReport report;
  EXPECT_EQ(conv.tensionsToCurrents(F, lsb, report), CurrentStatus::kClamped);
  EXPECT_EQ(report.clamped, 1);
  const double per_lsb = tensionPerLsb(conv.motor(0));
  EXPECT_EQ(lsb[3], static_cast<int>(std::lround(1.0 / per_lsb)));
  EXPECT_EQ(lsb[2], static_cast<int>(std::lround(2.0 / per_lsb)));
  EXPECT_EQ(lsb[1], -static_cast<int>(std::lround(3.0 / per_lsb)));
  EXPECT_EQ(lsb[0], 648);
  VectorX back(4);
  conv.currentsToTensions(lsb, back);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(back[j], F[j], 0.5 * per_lsb + 1e-12);
  EXPECT_NEAR(back[3], 648 * per_lsb, 1e-12);

  testing::AllocationCounter counter;
  for (int i = 0; i < 100; ++i) {
    (void)conv.tensionsToCurrents(F, lsb, report);
    conv.currentsToTensions(lsb, back);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(CurrentConverter, BadMotorsAreRefusedWhenTheModelIsBuilt) {
  RobotDescription d = testing::sampleSv2WithDevices();
  d.motors[2].spool_radius = 0.0;
  auto r = buildModel(d);
  ASSERT_FALSE(r.hasValue());
  EXPECT_NE(r.error().message.find("motors[2].spool_radius"), std::string::npos);

  d = testing::sampleSv2WithDevices();
  d.tendons[1].motor = 0;
  auto dup = buildModel(d);
  ASSERT_FALSE(dup.hasValue());
  EXPECT_NE(dup.error().message.find("tendons[1].motor"), std::string::npos);
  EXPECT_NE(dup.error().message.find("one tendon per motor"), std::string::npos);

  d = testing::sampleSv2WithDevices();
  d.motors[0].direction = 0;
  auto dir = buildModel(d);
  ASSERT_FALSE(dir.hasValue());
  EXPECT_NE(dir.error().message.find("motors[0].direction"), std::string::npos);

  // A tendon without a motor is a valid model, but no current converter can drive it.
  d = testing::sampleSv2WithDevices();
  d.tendons[3].motor = -1;
  const Model model = buildModel(d).value();
  EXPECT_EQ(model.motors[3].tendon, -1);
  auto conv = CurrentConverter::create(model);
  ASSERT_FALSE(conv.hasValue());
  EXPECT_NE(conv.error().message.find("tendons[3]"), std::string::npos);
  EXPECT_THROW(CurrentConverter{model}, SetupError);
}

}  // namespace
}  // namespace softshape
