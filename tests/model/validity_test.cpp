// The model's validity domain (docs/model.md §8): checkState/findStateFault on the state, and
// buildModel's plausible ranges for a RobotDescription built in code.

#include "softshape/model/validity.hpp"

#include <cmath>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <limits>
#include <string>

#include "softshape/model/model.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape {
namespace {

using ::testing::HasSubstr;

RobotDescription sv1() {
  return loadRobot("sv1").value();
}

Model sv1Model() {
  return buildModel(sv1()).value();
}

std::string stateError(const Model& m, const VectorX& q, const VectorX& v = VectorX()) {
  const Status st = v.size() == 0 ? checkState(m, q) : checkState(m, q, v);
  return st ? std::string() : st.message();
}

TEST(StateValidity, AcceptsStatesInsideTheDomain) {
  const Model m = sv1Model();
  for (const Vector3& q : {Vector3(0.0, 0.0, 0.0),
                           Vector3(0.3, -0.2, 0.004),
                           Vector3(4.44, 4.44, 0.0),    // |Δ| = 6.279 rad < 2π
                           Vector3(0.0, 0.0, -0.085),   // L = 0.010 m > L0/10 = 0.0095 m
                           Vector3(0.0, 0.0, 0.85)}) {  // L = 0.945 m < 10 L0 = 0.95 m
    EXPECT_EQ(stateError(m, q), "") << q.transpose();
    EXPECT_TRUE(findStateFault(m, q, Vector3::Zero()).ok()) << q.transpose();
  }
}

TEST(StateValidity, RefusesAbsurdBendingWithCoordinateValueAndBound) {
  const Model m = sv1Model();
  const std::string e = stateError(m, Vector3(1e200, 1e200, 1e200));
  EXPECT_THAT(e, HasSubstr("S1.dx = 1e+200 rad: bending |Δ| = 1.41421e+200 rad of segment S1"));
  EXPECT_THAT(e, HasSubstr("expected |Δ| <= 2π = 6.2832 rad"));
  const StateCheck c = findStateFault(m, Vector3(4.45, -4.45, 0.0), VectorX());
  EXPECT_EQ(c.fault, StateFault::kBending);
  EXPECT_NEAR(c.measure, std::hypot(4.45, 4.45), 1e-12);
  EXPECT_EQ(findStateFault(m, Vector3(0.1, -7.0, 0.0), VectorX()).coordinate, 1);  // the larger
}

TEST(StateValidity, RefusesANonPositiveOrTooShortSegment) {
  const Model m = sv1Model();
  EXPECT_THAT(stateError(m, Vector3(0.0, 0.0, -0.1)),
              HasSubstr("S1.dL = -0.1 m: length L0 + δL = -0.005 m of segment S1: expected "
                        "0.0095..0.95 m"));
  const StateCheck zero = findStateFault(m, Vector3(0.0, 0.0, -0.095), VectorX());
  EXPECT_EQ(zero.fault, StateFault::kTooShort);
  EXPECT_EQ(zero.coordinate, 2);
  EXPECT_EQ(findStateFault(m, Vector3(0.0, 0.0, -0.086), VectorX()).fault, StateFault::kTooShort);
  EXPECT_EQ(findStateFault(m, Vector3(0.0, 0.0, 0.9), VectorX()).fault, StateFault::kTooLong);
}

TEST(StateValidity, RefusesNonFiniteCoordinatesAndVelocities) {
  const Model m = sv1Model();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(stateError(m, Vector3(0.0, nan, 0.0)),
              HasSubstr("S1.dy = nan: expected a finite number [rad]"));
  EXPECT_THAT(stateError(m, Vector3(0.0, 0.0, -inf)),
              HasSubstr("S1.dL = -inf: expected a finite number [m]"));
  EXPECT_THAT(stateError(m, Vector3::Zero(), Vector3(0.0, 0.0, inf)),
              HasSubstr("velocity of S1.dL = inf: expected a finite number [m/s]"));
  const StateCheck c = findStateFault(m, Vector3::Zero(), Vector3(nan, 0.0, 0.0));
  EXPECT_EQ(c.fault, StateFault::kNotFinite);
  EXPECT_TRUE(c.velocity);
  EXPECT_THAT(stateError(m, VectorX::Zero(2)), HasSubstr("expected nq = 3"));
}

TEST(StateValidity, FrozenCoordinatesCountAsZero) {
  // SV2: S2's δL is frozen (L = L0); its bending coordinates are q[3], q[4].
  const Model m = buildModel(loadRobot("sv2").value()).value();
  VectorX q = VectorX::Zero(m.nq);
  EXPECT_EQ(stateError(m, q), "");
  q[4] = 7.0;
  const StateCheck c = findStateFault(m, q, VectorX());
  EXPECT_EQ(c.fault, StateFault::kBending);
  EXPECT_EQ(c.segment, 1);
  EXPECT_EQ(c.coordinate, 4);
  EXPECT_EQ(describeState(m, q), "(S1.dx 0, S1.dy 0, S1.dL 0, S2.dx 0, S2.dy 7)");
}

struct Absurd {
  const char* label;
  void (*edit)(RobotDescription&);
  const char* message;
};

TEST(BuildModelRanges, RefusesImplausibleParametersWithFieldValueAndRange) {
  const Absurd cases[] = {
      {"radius",
       [](RobotDescription& d) { d.segments[0].radius = 1e200; },
       "field 'segments[0].radius': value 1e+200 m: expected 0.0001..1 m (plausible range"},
      {"rest length",
       [](RobotDescription& d) { d.segments[0].rest_length = 1e200; },
       "field 'segments[0].rest_length': value 1e+200 m: expected 0.001..10 m"},
      {"Young's modulus",
       [](RobotDescription& d) { d.segments[0].youngs_modulus = 1e200; },
       "field 'segments[0].youngs_modulus': value 1e+200 Pa: expected 100..1e+12 Pa"},
      {"density",
       [](RobotDescription& d) { d.segments[0].mass = 1e4; },
       "field 'segments[0].mass': value 10000 kg (density 3.17219e+07 kg/m^3): expected a density"},
      {"eta",
       [](RobotDescription& d) { d.segments[0].damping_eta = 1e200; },
       "field 'segments[0].damping.eta': value 1e+200 s: expected 0..100 s"},
      {"damping diagonal",
       [](RobotDescription& d) {
         d.segments[0].damping_eta.reset();
         d.segments[0].damping_diagonal = Vector3(0.1, 0.1, 1e200);
       },
       "field 'segments[0].damping.diagonal[2]': value 1e+200: expected 0..1e+08 N*s/m"},
      {"stiffness",
       [](RobotDescription& d) { d.segments[0].stiffness_diagonal = Vector3(1e200, 1.0, 1.0); },
       "field 'segments[0].stiffness[0]': value 1e+200: expected (0, 1e+12] N*m/rad"},
      {"rigid-body mass",
       [](RobotDescription& d) { d.rigid_bodies[0].mass = 1e6; },
       "field 'rigid_bodies[0].mass': value 1e+06 kg: expected 0..1000 kg"},
      {"rigid-body com",
       [](RobotDescription& d) { d.rigid_bodies[0].com = Vector3(0, 0, 1e3); },
       "field 'rigid_bodies[0]': expected a finite com [m] within 10 m of the tip"},
      {"gravity",
       [](RobotDescription& d) { d.gravity = Vector3(0, 0, -1e200); },
       "field 'gravity': expected a finite vector of norm <= 100 m/s^2"},
  };
  for (const Absurd& c : cases) {
    RobotDescription d = sv1();
    c.edit(d);
    const auto m = buildModel(d);
    ASSERT_FALSE(m.hasValue()) << c.label << " accepted";
    EXPECT_THAT(m.error().message, HasSubstr(c.message)) << c.label;
  }
}

TEST(BuildModelRanges, AcceptsTheBuiltinRobotsAndAMasslessSegment) {
  EXPECT_TRUE(buildModel(loadRobot("sv2").value()).hasValue());
  RobotDescription d = sv1();
  d.segments[0].mass = 0.0;
  const auto m = buildModel(d);
  EXPECT_TRUE(m.hasValue()) << (m ? "" : m.error().message);
}

}  // namespace
}  // namespace softshape
