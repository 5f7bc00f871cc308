// The thesis's simulation claims, each against a computation that explains our number: the
// linear error dynamics of PID+ (its overshoot with all closed-loop roots real), and PD's
// steady error from the statics at the reached state. Inline specs with the thesis's gains
// (Tables IV/V) on the ideal torque path at 100 Hz, no integral reset, no deadband.

#include <Eigen/Eigenvalues>
#include <cmath>
#include <gtest/gtest.h>
#include <string>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::experiment {
namespace {

Model builtin(const std::string& name) {
  return buildModel(loadRobot(name).value()).value();
}

CaseResult runOne(const Model& model, const std::string& yaml) {
  auto spec = parseExperimentYaml(yaml, "claims.yaml");
  EXPECT_TRUE(spec) << spec.error().message;
  const auto cases = expandCases(*spec);
  EXPECT_EQ(cases.size(), 1u);
  return runCase(model, *spec, cases.at(0));
}

/// Step response e(t) of m ë + c ė + k e + k_i ∫e = 0 from e = 1, ė = 0, ∫e = 0 (the PID+ error
/// of one coordinate with G and K compensated: c = D + K_D, k = K_P + K_aa, K q̄ being fed forward
/// but K q acting): overshoot = −min e [fraction of the step] and the time of that minimum [s].
/// Semi-implicit Euler with a step far below the fast pole's time constant m/c.
struct LinearPeak {
  double overshoot{0.0};
  double time{0.0};
};
LinearPeak linearPidStep(double m, double c, double k, double ki, double duration) {
  const double dt = 1e-5;
  double e = 1.0;
  double ed = 0.0;
  double z = 0.0;
  LinearPeak peak;
  const auto steps = static_cast<long>(duration / dt);
  for (long i = 1; i <= steps; ++i) {
    ed = (ed - dt * (k * e + ki * z) / m) / (1.0 + dt * c / m);
    e += dt * ed;
    z += dt * e;
    if (-e > peak.overshoot) peak = {-e, static_cast<double>(i) * dt};
  }
  return peak;
}

TEST(ThesisClaims, PidPlusOvershootsWithRealRootsBecauseOfItsIntegralZero) {
  // Thesis Table IV: PID+ on M1 has 0 % overshoot. Ours has about 7 %; the loop is not
  // underdamped: all roots of m s³ + (D + K_D) s² + (K_P + K_aa) s + K_I are real, and the
  // overshoot comes from the zero at −K_I/K_P lying just beyond the slowest pole.
  const Model model = builtin("sv1");
  const double kp = 15.0;
  const double kd = 0.5;
  const double ki = 10.0;
  VectorX q_bar(3);
  q_bar << 0.2, 0.0, 0.0;
  Data data(model);
  computeDynamicsTerms(model, data, q_bar, VectorX::Zero(3));
  const double m = data.M(0, 0);
  const double c = model.damping[0] + kd;
  const double k_aa = model.stiffness[0];
  // Roots of the characteristic cubic (companion matrix).
  Eigen::Matrix3d companion = Eigen::Matrix3d::Zero();
  companion(0, 0) = -c / m;
  companion(0, 1) = -(kp + k_aa) / m;
  companion(0, 2) = -ki / m;
  companion(1, 0) = 1.0;
  companion(2, 1) = 1.0;
  const Eigen::Vector3cd roots = Eigen::EigenSolver<Eigen::Matrix3d>(companion).eigenvalues();
  double slowest = -1e300;
  for (const auto& r : roots) {
    EXPECT_EQ(r.imag(), 0.0) << r;  // real: no underdamped pair
    EXPECT_LT(r.real(), 0.0);
    slowest = std::max(slowest, r.real());
  }
  EXPECT_NEAR(slowest, -0.613, 0.001);  // [1/s]; the zero is at −K_I/K_P = −0.667
  EXPECT_LT(-ki / kp, slowest);

  const LinearPeak linear = linearPidStep(m, c, kp + k_aa, ki, 5.0);
  const LinearPeak without_k_aa = linearPidStep(m, c, kp, ki, 5.0);
  const CaseResult r = runOne(model, R"(id: C
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
duration: 5.0
control_rate: 100.0
controllers:
  - {label: "PID+", law: pidplus, kp: 15, kd: 0.5, ki: 10}
)");
  ASSERT_TRUE(r.ok()) << r.message;
  const StepMetrics& dx = r.steps.at(0).coordinates.at(0);
  // Measured: simulated 7.03 % at 0.97 s; linear 6.99 % at 0.98 s (9.50 % without K_aa).
  EXPECT_NEAR(dx.overshoot, 100.0 * linear.overshoot, 0.3);
  EXPECT_NEAR(dx.peak_time, linear.time, 0.05);
  EXPECT_GT(100.0 * without_k_aa.overshoot - dx.overshoot, 2.0);  // K_aa belongs in the equation
  EXPECT_GT(dx.overshoot, 5.0);  // the thesis's 0 % does not hold here
}

TEST(ThesisClaims, PdKeepsTheErrorTheStaticsGiveAtTheReachedState) {
  // Thesis Table V: PD on M2 keeps 0.053 % (S1) / 0.060 % (S2). At rest PD balances
  // K_P (q̄_a − q_a) = G_a(q) + K_a q_a on the actuated coordinates: with this model's bending
  // stiffness that is a few percent, and the run ends exactly there.
  const Model model = builtin("sv2");
  const CaseResult r = runOne(model, R"(id: C
robot: sv2
targets: passive
reference: [{time: 0, target: [0.3, 0]}]
duration: 10.0
control_rate: 100.0
controllers:
  - {label: "PD", law: pd, kp: 52, kd: 3}
)");
  ASSERT_TRUE(r.ok()) << r.message;
  const runlog::Table& log = r.log;
  const int last = log.rows - 1;
  const int nq = model.nq;
  VectorX q(nq);
  static const char* const kNames[] = {"q_S1_dx", "q_S1_dy", "q_S1_dL", "q_S2_dx", "q_S2_dy"};
  ASSERT_EQ(nq, 5);
  for (int i = 0; i < nq; ++i) {
    const int col = log.column(kNames[i]);
    ASSERT_GE(col, 0) << kNames[i];
    q[i] = log.at(last, col);
  }
  ASSERT_EQ(r.setpoints.size(), 1u);
  const VectorX& q_bar = r.setpoints[0].target;
  Data data(model);
  const VectorX& g = computeGravity(model, data, q);
  for (const int i : model.actuated_indices) {
    if (model.stiffness[i] == 0.0) continue;  // a frozen coordinate
    const double static_error = (g[i] + model.stiffness[i] * q[i]) / 52.0;
    EXPECT_NEAR(q_bar[i] - q[i], static_error, 1e-5 + 1e-3 * std::abs(static_error)) << i;
  }
  // The claim "PD keeps a small error" holds in kind; its size here is ≈ 3 %, not 0.05 %.
  const int s2 = model.unactuated_indices.at(0);
  const double e_s2 = r.steps.at(0).coordinates.at(static_cast<std::size_t>(s2)).steady_state_error;
  EXPECT_LT(e_s2, -1.0);  // % of the step, short of the target
  EXPECT_GT(e_s2, -6.0);
}

TEST(ThesisClaims, TheRigVariantHasTheStiffnessTableVIsPdErrorImpliesByStatics) {
  // Table VI (SV1 hardware): PD with K_P = 9.5, K_D = 0.6 keeps −3.83 % at q̄ = (0.2, 0, 0). At rest
  // K_P (q̄ − q) = K q + G(q): the bending stiffness that balances it, with sv1's own gravity term.
  const Model nominal = builtin("sv1");
  const Model rig = builtin("sv1_rig");
  const double e = 0.0383;
  VectorX q(3);
  q << 0.2 * (1.0 - e), 0.0, 0.0;
  Data data(nominal);
  const double g = computeGravity(nominal, data, q)[0];
  const double k_fit = (9.5 * e * 0.2 - g) / q[0];  // [N·m/rad]; measured 0.4683 (G = −0.0173)
  EXPECT_NEAR(rig.stiffness[0], k_fit, 1e-4 * k_fit);
  EXPECT_NEAR(rig.stiffness[1], k_fit, 1e-4 * k_fit);
  EXPECT_NEAR(rig.stiffness[2], nominal.stiffness[2], 1e-4 * nominal.stiffness[2]);  // axial kept
  for (int i = 0; i < 3; ++i)  // the damping stays the nominal η K
    EXPECT_NEAR(rig.damping[i], nominal.damping[i], 1e-3 * nominal.damping[i]) << i;
  EXPECT_LT(k_fit, 0.2 * nominal.stiffness[0]);  // the rig is far softer than E I/L0 says

  // The hardware gains on the stack path (the real actuator, current quantum 2.69 mA, which
  // moves PD's resting point by up to ±0.5 points between neighbouring stiffnesses), with the
  // thesis's deadband and integral reset, 10 s.
  const std::string spec = R"(id: C
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
duration: 10.0
control_rate: 100.0
control_path: stack
controller_defaults: {deadband: [1.0e-3, 1.0e-3, 5.0e-5], reset_integral: true}
controllers:
  - {label: "PD", law: pd, kp: 9.5, kd: 0.6}
)";
  const CaseResult on_rig = runOne(rig, spec);
  const CaseResult on_nominal = runOne(nominal, spec);
  ASSERT_TRUE(on_rig.ok()) << on_rig.message;
  ASSERT_TRUE(on_nominal.ok()) << on_nominal.message;
  const double e_rig = on_rig.steps.at(0).coordinates.at(0).steady_state_error;
  const double e_nominal = on_nominal.steps.at(0).coordinates.at(0).steady_state_error;
  // Measured: −4.14 % on sv1_rig, −26.2 % on sv1, against the thesis's −3.83 %.
  EXPECT_NEAR(e_rig, -3.83, 0.6);
  EXPECT_LT(e_nominal, -20.0);
}

}  // namespace
}  // namespace softshape::experiment
