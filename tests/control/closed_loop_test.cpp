// Closed-loop behaviour of the six laws on the nominal SV1/SV2 models, with a private RK4
// integrator (dt 1e-4) and the controller in a 100 Hz zero-order hold (closed_loop_sim.hpp).
#include <gtest/gtest.h>
#include <limits>
#include <utility>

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

TEST(ClosedLoop, PdLeavesSteadyErrorThatPdPlusRemoves) {
  const Model model = sv1();
  const auto pd = makeController(model, "pd", "kp=10,kd=0.5").value();
  const auto pd_plus = makeController(model, "pdplus", "kp=10,kd=0.5").value();
  const ClosedLoopResult r_pd = runSv1(model, model, pd);
  const ClosedLoopResult r_plus = runSv1(model, model, pd_plus);
  // PD settles where K_P ẽ = K q + G(q): ẽ_x ≈ (K q̄ + G)/(K_P + K) ≈ 0.049 rad, steady over the
  // window
  EXPECT_GT(r_pd.final_error, 0.03);
  EXPECT_LT(r_pd.final_error, 0.07);
  EXPECT_NEAR(r_pd.final_window_error, r_pd.final_error, 1e-4) << "PD must have settled";
  EXPECT_LT(r_plus.final_window_error, 1e-4);
  // with the same gains, PD+ is inside 1 % where PD (needing K_P ≈ 400) is not
  EXPECT_LT(r_plus.final_window_error, 0.01 * 0.2);
}

TEST(ClosedLoop, IntegralLawsRemoveSteadyErrorUnderStiffnessMismatch) {
  const Model plant = sv1(1.2);  // the real robot is 20 % stiffer than the controller's model
  const Model controller_model = sv1(1.0);
  const auto pd_plus = makeController(controller_model, "pdplus", "kp=10,kd=0.5").value();
  const ClosedLoopResult r_plus = runSv1(plant, controller_model, pd_plus);
  // PD+: K_P ẽ = ΔK q̄ − K_plant ẽ ⇒ ẽ ≈ 0.2 ΔK_x / (K_P + 1.2 K_x) ≈ 0.0096 rad
  EXPECT_GT(r_plus.final_error, 0.007);
  EXPECT_NEAR(r_plus.final_window_error, r_plus.final_error, 1e-4);
  for (const auto& [name, gains] : {std::pair{"pidplus", "kp=10,kd=0.5,ki=20"},
                                    std::pair{"psatid-tanh", "kp=10,kd=0.5,ki=20"},
                                    std::pair{"psatid-poly", "kp=10,kd=0.5,ki=20,p=2"}}) {
    const auto params = makeController(controller_model, name, gains).value();
    const ClosedLoopResult r = runSv1(plant, controller_model, params);
    EXPECT_LT(r.final_window_error, 0.01 * 0.2) << name;
    EXPECT_LT(r.final_window_error, 0.05 * r_plus.final_error) << name;
  }
}

TEST(ClosedLoop, Sv2ReachesPassiveTargetThroughUnderactuatedReference) {
  const Model model = buildModel(softshape::testing::sampleSv2()).value();
  const VectorX q_u_target = Eigen::Vector2d(0.3, 0.0);
  const auto reference =
      SetpointReference::create(model,
                                {Setpoint{q_u_target, std::numeric_limits<double>::infinity()}},
                                TargetSpace::kPassive);
  ASSERT_TRUE(reference) << reference.error().message;
  const SetpointReference& ref = *reference;
  const VectorX& q_bar_a = ref.actuated(0);
  ASSERT_EQ(q_bar_a.size(), 3);
  ASSERT_GT(q_bar_a.head<2>().cwiseAbs().maxCoeff(), 0.01) << "S1 must tilt to hold S2 bent";
  const auto params = makeController(model, "pidplus", "kp=10,kd=0.5,ki=20").value();
  testing::ClosedLoopOptions options;
  options.duration = 6.0;
  const ClosedLoopResult r = runClosedLoop(
      model, model, params, [&](double t) -> const VectorX& { return ref.actuatedAt(t); }, options);
  ASSERT_TRUE(r.finite);
  EXPECT_LT(r.final_window_error, 0.01 * q_bar_a.cwiseAbs().maxCoeff()) << r.q.transpose();
  const Eigen::Vector2d q_u(r.q[model.unactuated_indices[0]], r.q[model.unactuated_indices[1]]);
  EXPECT_LT((q_u - q_u_target).cwiseAbs().maxCoeff(), 0.01 * 0.3)
      << "q_u = " << q_u.transpose() << ", q_bar_a = " << q_bar_a.transpose();
}

}  // namespace
}  // namespace softshape::control
