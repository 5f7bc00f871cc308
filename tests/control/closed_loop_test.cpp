// Closed-loop behaviour of the six laws on the nominal SV1/SV2 models, with a private RK4
// integrator (dt 1e-4) and the controller in a 100 Hz zero-order hold (closed_loop_sim.hpp).
#include <gtest/gtest.h>

#include "softshape/control/controller.hpp"
#include "softshape/control/reference.hpp"

#include "closed_loop_sim.hpp"
#include "sample_robots.hpp"

namespace softshape::control {
namespace {

using testing::ClosedLoopResult;
using testing::runClosedLoop;

Model sv1(double stiffness_factor = 1.0) {
  RobotDescription d = softshape::testing::sampleSv1();
  for (auto& s : d.segments) s.youngs_modulus *= stiffness_factor;
  return buildModel(d).value();
}

const VectorX& sv1Target() {
  static const VectorX target = (VectorX(3) << 0.2, 0.0, 0.0).finished();
  return target;
}

ClosedLoopResult runSv1(const Model& plant, const Model& ctrl, const ControllerParams& params) {
  return runClosedLoop(plant, ctrl, params, [](double) -> const VectorX& { return sv1Target(); });
}

struct LawCase {
  const char* name;
  const char* gains;
};

class ClosedLoopSv1 : public ::testing::TestWithParam<LawCase> {};

TEST_P(ClosedLoopSv1, ReachesAndHoldsTargetWithinOnePercent) {
  const Model model = sv1();
  const auto params = makeController(model, GetParam().name, GetParam().gains);
  ASSERT_TRUE(params) << params.error().message;
  const ClosedLoopResult r = runSv1(model, model, *params);
  ASSERT_TRUE(r.finite);
  EXPECT_LE(r.final_window_error, 0.01 * 0.2) << GetParam().name << " final q " << r.q.transpose();
  EXPECT_TRUE(isUsable(r.last_status));
}

INSTANTIATE_TEST_SUITE_P(SixLaws,
                         ClosedLoopSv1,
                         ::testing::Values(LawCase{"pd", "kp=400,kd=0.2"},
                                           LawCase{"pid", "kp=10,kd=0.5,ki=20"},
                                           LawCase{"pdplus", "kp=5,kd=0.5"},
                                           LawCase{"pidplus", "kp=10,kd=0.5,ki=20"},
                                           LawCase{"psatid-tanh", "kp=10,kd=0.5,ki=20"},
                                           LawCase{"psatid-poly", "kp=10,kd=0.5,ki=20,p=2"}),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

}  // namespace
}  // namespace softshape::control
