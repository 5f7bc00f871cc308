// The thesis's claims about its simulation results (§VI-A, E, F; Tables IV/V), each checked on the
// built-in experiments (experiments/m{1,2}_*.yaml: the thesis's gains, 100 Hz zero-order hold,
// the §IV-D deadband and integral reset, 10 s records; `--variant plain`: neither feature, 5 s).
// A claim that does not hold here is tested as not holding, so a change of a controller, a spec
// or the model shows up. Tolerances are set around the values measured when the tests were written
// (stated in each comment); docs/reproduction.md quotes the same numbers.

#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <string>
#include <vector>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::experiment {
namespace {

Model build(RobotDescription description) {
  auto model = buildModel(description);
  EXPECT_TRUE(model) << model.error().message;
  return *model;
}

const Model& robot(int m) {
  static const Model sv1 = build(loadRobot("sv1").value());
  static const Model sv2 = build(loadRobot("sv2").value());
  return m == 1 ? sv1 : sv2;
}

/// SV2 with the passive segment's Kelvin–Voigt time η (D = η K) replaced: plant and controller
/// model alike (no law uses D, so this only changes the plant's S2 damping).
Model sv2WithS2Eta(double eta) {
  RobotDescription d = loadRobot("sv2").value();
  d.segments.at(1).damping_eta = eta;
  return build(d);
}

ExperimentSpec spec(const std::string& id, int m, const std::string& variant = "") {
  auto s = builtinExperiment(id, m);
  EXPECT_TRUE(s) << s.error().message;
  if (variant.empty()) return *s;
  auto v = selectVariant(*s, variant);
  EXPECT_TRUE(v) << v.error().message;
  return *v;
}

/// Keeps only the controllers whose label is in `labels` (cheaper sweeps).
ExperimentSpec only(ExperimentSpec s, const std::vector<std::string>& labels) {
  std::erase_if(s.controllers, [&](const ControllerSpec& c) {
    return std::find(labels.begin(), labels.end(), c.label) == labels.end();
  });
  return s;
}

std::vector<CaseResult> run(const ExperimentSpec& s, const Model& model) {
  CampaignOptions options;
  options.jobs = 2;
  options.keep_logs = false;
  return runCampaign(model, s, options);
}
std::vector<CaseResult> run(const std::string& id, int m, const std::string& variant = "") {
  return run(spec(id, m, variant), robot(m));
}

const CaseResult& find(const std::vector<CaseResult>& rs,
                       const std::string& label,
                       std::size_t level = 0) {
  for (const auto& r : rs)
    if (r.spec.controller.label == label && r.spec.level_index == level) return r;
  ADD_FAILURE() << "no case " << label << " level " << level;
  return rs.front();
}

/// The table cell of segment `seg` (0 = S1, 1 = S2) of the case's single step.
const StepMetrics& cell(const std::vector<CaseResult>& rs,
                        const std::string& label,
                        std::size_t seg = 0,
                        std::size_t level = 0) {
  const CaseResult& r = find(rs, label, level);
  EXPECT_TRUE(r.ok()) << label << ": " << r.message;
  return r.segments.at(0).at(seg);
}

double ts(const StepMetrics& m) {
  return m.settled ? m.settling_time : std::numeric_limits<double>::infinity();
}

const std::vector<std::string> kModelBased = {"PD+", "PID+", "P-SatI-D s_t", "P-SatI-D s_p"};

TEST(ReproductionClaims, ModelBasedControllersReachZeroErrorUpToTheDeadband) {
  // Thesis §VI-A: perfect tracking in simulation for all controllers but PD. With the 1 mrad
  // deadband the error stops inside it: at most 1e-3 / 0.2 = 0.5 % of M1's step. Measured (SI,
  // default): M1 PD+ −3e−4, PID+ −0.18, P-SatI-D −0.49 %; M2 S1/S2 at most 0.47 %.
  // Without the deadband (`no-deadband`): M1 PD+ and PID+ −2e−13 %, P-SatI-D −0.007 %; M2 PD+
  // and PID+ ≤ 5e−9 %, P-SatI-D −0.46 % as with the deadband: at 10 s it is still converging on
  // its slow integral mode, the deadband is not what stops it.
  for (const int m : {1, 2}) {
    const auto features = run("SI", m);
    const auto no_deadband = run("SI", m, "no-deadband");
    for (const auto& label : kModelBased) {
      for (std::size_t seg = 0; seg < static_cast<std::size_t>(m); ++seg) {
        const StepMetrics& f = cell(features, label, seg);
        EXPECT_TRUE(f.settled) << "M" << m << " " << label;
        EXPECT_LT(std::abs(f.steady_state_error), 0.5) << "M" << m << " " << label;
        const StepMetrics& n = cell(no_deadband, label, seg);
        EXPECT_TRUE(n.settled) << "M" << m << " " << label;
        const bool slow = m == 2 && label.starts_with("P-SatI-D");
        EXPECT_LT(std::abs(n.steady_state_error), slow ? 0.5 : (m == 1 ? 0.01 : 1e-6))
            << "M" << m << " " << label;
        if (slow) {
          EXPECT_NEAR(n.steady_state_error, f.steady_state_error, 1e-3) << label;
        }
      }
    }
    // The exactly compensated laws end at the integrator's precision without the deadband.
    for (const std::string label : {"PD+", "PID+"})
      EXPECT_LT(std::abs(cell(no_deadband, label).steady_state_error), 1e-6) << "M" << m;
  }
}

TEST(ReproductionClaims, PdKeepsAnErrorOfAFewPercentOnM2AndDivergesOnM1) {
  // Thesis: PD keeps 0.0563 % (M1), 0.053 / 0.060 % (M2). Here PD on M1 diverges (the sampled
  // derivative, tests/control/sampled_stability_test.cpp) and on M2 keeps the statics' error
  // K_P e = G + K q (ThesisClaims.PdKeepsTheErrorTheStaticsGiveAtTheReachedState): measured
  // −3.684 % (S1), −3.131 % (S2), outside the ±2 % band, so never settled.
  const auto m1 = run("SI", 1);
  EXPECT_EQ(find(m1, "PD").status, CaseStatus::kDiverged);
  const auto m2 = run("SI", 2);
  const StepMetrics& s1 = cell(m2, "PD", 0);
  const StepMetrics& s2 = cell(m2, "PD", 1);
  EXPECT_NEAR(s1.steady_state_error, -3.684, 0.05);
  EXPECT_NEAR(s2.steady_state_error, -3.131, 0.05);
  EXPECT_FALSE(s1.settled);
  EXPECT_FALSE(s2.settled);
}

TEST(ReproductionClaims, S2SettlesLaterThanS1OnlyForTheFastControllers) {
  // Thesis §VI-A: S2 settles later than S1, by 0.3595 s on average. Measured (M2 SI, default):
  // S2 − S1 = PID +0.234, PD+ +0.456, PID+ +0.261 s; P-SatI-D s_t −0.228, s_p −0.228 s (S1's
  // reference is solved from S2's and both converge on the same slow integral mode); mean over
  // the five +0.099 s. PD settles in neither.
  const auto rs = run("SI", 2);
  double sum = 0.0;
  int n = 0;
  for (const std::string label : {"PID", "PD+", "PID+", "P-SatI-D s_t", "P-SatI-D s_p"}) {
    const double lag = ts(cell(rs, label, 1)) - ts(cell(rs, label, 0));
    ASSERT_TRUE(std::isfinite(lag)) << label;
    if (label.starts_with("P-SatI-D")) {
      EXPECT_NEAR(lag, -0.228, 0.05) << label;
    } else {
      EXPECT_GT(lag, 0.15) << label;
      EXPECT_LT(lag, 0.55) << label;
    }
    sum += lag;
    ++n;
  }
  EXPECT_NEAR(sum / n, 0.099, 0.03);
}

TEST(ReproductionClaims, PSatIDDoesNotOvershoot) {
  // Thesis Table V: 0 % for both P-SatI-D on M2 (Table IV: 0.156 / 0.148 % on M1). Measured: 0
  // (below the 0.1 % resolution) on SI M1 and M2, with and without the features, and at every
  // K_I level of VI on M1 and M2.
  for (const int m : {1, 2}) {
    const std::vector<std::string> satid = {"P-SatI-D s_t", "P-SatI-D s_p"};
    for (const auto& rs :
         {run("SI", m), run("SI", m, "plain"), run(only(spec("VI", m), satid), robot(m))}) {
      for (const auto& r : rs) {
        if (!r.spec.controller.label.starts_with("P-SatI-D")) continue;
        ASSERT_TRUE(r.ok()) << r.message;
        for (const auto& seg : r.segments.at(0))
          EXPECT_EQ(seg.overshoot, 0.0)
              << "M" << m << " " << r.spec.controller.label << " " << r.spec.variation;
      }
    }
  }
}

TEST(ReproductionClaims, PdAndPdPlusGainFromAHigherKp) {
  // Thesis §VI-A: PD and PD+ need much higher K_P (Tables IV/V: 32, 21 on M1 and 52, 47 on M2
  // against at most 16 for the others). Here (VP): PD+'s settling time falls monotonically with
  // K_P (M1 0.744 s at −20 % to 0.521 s at +20 %; M2 S1 likewise), and PD's error on M2 shrinks
  // with K_P as the statics e = (K q̄ + G) / (K + K_P) say. PD on M1 diverges at every level.
  const auto table = spec("SI", 2);
  for (const auto& c : table.controllers) {
    if (c.label == "PD" || c.label == "PD+") continue;
    EXPECT_GT(47.0, 2.0 * c.kp[0]) << c.label;  // the gain tables, as the thesis gives them
  }
  for (const int m : {1, 2}) {
    const auto rs = run(only(spec("VP", m), {"PD", "PD+"}), robot(m));
    for (std::size_t level = 1; level < 9; ++level) {
      EXPECT_LT(ts(cell(rs, "PD+", 0, level)), ts(cell(rs, "PD+", 0, level - 1))) << level;
      if (m == 2) {
        EXPECT_GT(cell(rs, "PD", 0, level).steady_state_error,
                  cell(rs, "PD", 0, level - 1).steady_state_error)
            << level;
      } else {
        EXPECT_EQ(find(rs, "PD", level).status, CaseStatus::kDiverged) << level;
      }
    }
    if (m == 1) {
      EXPECT_NEAR(ts(cell(rs, "PD+", 0, 0)), 0.744, 0.01);
      EXPECT_NEAR(ts(cell(rs, "PD+", 0, 8)), 0.521, 0.01);
    }
  }
}

TEST(ReproductionClaims, PSatIDSettlesFasterThanPidPlusAcrossKiOnlyWithoutTheReset) {
  // Thesis §VI-E: P-SatI-D s_t settles 59.62 % faster than PID+ on average over the K_I levels.
  // With the reset (default VI) PID+ is the faster one at every level: M1 PID+ 0.42–0.47 s against
  // P-SatI-D 0.99–2.82 s; M2 (S1) PID+ 0.64–0.71 s against 4.10–7.14 s. Without the features
  // (`plain`, 5 s) it holds on M1 at every level (s_t 0.99–2.81 s against PID+ 2.99–3.51 s, mean
  // reduction 48.8 %), and on M2 neither settles at most levels.
  for (const int m : {1, 2}) {
    const auto rs = run(only(spec("VI", m), {"PID+", "P-SatI-D s_t", "P-SatI-D s_p"}), robot(m));
    for (std::size_t level = 0; level < 9; ++level) {
      for (const std::string label : {"P-SatI-D s_t", "P-SatI-D s_p"})
        EXPECT_GT(ts(cell(rs, label, 0, level)), 2.0 * ts(cell(rs, "PID+", 0, level)))
            << "M" << m << " " << label << " level " << level;
    }
  }
  // P-SatI-D's settling is set by its integral: it falls monotonically with K_I (M1 s_t 2.809 s at
  // −20 % to 0.993 s at +20 %; the thesis's 1.195 s lies between our +5 % and +10 %).
  const auto m1 = run(only(spec("VI", 1), {"P-SatI-D s_t"}), robot(1));
  for (std::size_t level = 1; level < 9; ++level)
    EXPECT_LT(ts(cell(m1, "P-SatI-D s_t", 0, level)), ts(cell(m1, "P-SatI-D s_t", 0, level - 1)));
  EXPECT_NEAR(ts(cell(m1, "P-SatI-D s_t", 0, 0)), 2.809, 0.02);
  EXPECT_NEAR(ts(cell(m1, "P-SatI-D s_t", 0, 8)), 0.993, 0.02);
  const auto plain = run(only(spec("VI", 1, "plain"), {"PID+", "P-SatI-D s_t"}), robot(1));
  double reduction = 0.0;
  for (std::size_t level = 0; level < 9; ++level) {
    const double pid_plus = ts(cell(plain, "PID+", 0, level));
    const double satid = ts(cell(plain, "P-SatI-D s_t", 0, level));
    ASSERT_TRUE(std::isfinite(pid_plus) && std::isfinite(satid)) << level;
    EXPECT_LT(satid, pid_plus) << level;
    reduction += (1.0 - satid / pid_plus) / 9.0;
  }
  EXPECT_NEAR(100.0 * reduction, 48.8, 1.5);
}

TEST(ReproductionClaims, PEqualsTwoIsNotTheFastestExponent) {
  // Thesis §VI-F: p = 2 performs best; the functions differ little for p > 10. Measured (Vp):
  // M1 T_s 1.891 (p = 1), 1.514 (p = 2), 1.491 (3), 1.488 (5, 10, 20) s; M2 S1 5.841, 5.362,
  // 5.302, 5.286, 5.285, 5.285 s. p = 1 is the slowest, p ≥ 3 slightly faster than p = 2.
  for (const int m : {1, 2}) {
    const auto rs = run("Vp", m);
    ASSERT_EQ(rs.size(), 6u);
    std::vector<double> t;
    for (std::size_t level = 0; level < 6; ++level) {
      t.push_back(ts(cell(rs, "P-SatI-D s_p", 0, level)));
      EXPECT_EQ(cell(rs, "P-SatI-D s_p", 0, level).overshoot, 0.0);
    }
    EXPECT_GT(t[0] - t[1], 0.3) << "M" << m;              // p = 1 slowest (0.377 s M1, 0.479 s M2)
    EXPECT_GT(t[1] - t[2], 0.015) << "M" << m;            // p = 3 beats p = 2 (0.023 s, 0.060 s)
    EXPECT_LT(std::abs(t[5] - t[3]), 0.005) << "M" << m;  // p = 5, 20 alike
  }
}

TEST(ReproductionClaims, PidPlusOvershootIsRemovedByTheIntegralReset) {
  // Thesis Tables IV/V: PID+ 0 % (M1), 0 / 7.5 % (M2 S1 / S2). Without the reset (plain) M1
  // overshoots 7.03 % (the integral's zero, ThesisClaims.PidPlusOvershoots...), M2 7.56 / 6.20 %;
  // with the reset (default) M1 0.88 %, M2 0.46 / 0 %: it holds to within 1 % only with the reset.
  const StepMetrics m1 = cell(run("SI", 1), "PID+");
  const StepMetrics m1_plain = cell(run("SI", 1, "plain"), "PID+");
  EXPECT_NEAR(m1.overshoot, 0.88, 0.2);
  EXPECT_NEAR(m1_plain.overshoot, 7.03, 0.2);
  const auto m2 = run("SI", 2);
  const auto m2_plain = run("SI", 2, "plain");
  EXPECT_NEAR(cell(m2, "PID+", 0).overshoot, 0.46, 0.2);
  EXPECT_EQ(cell(m2, "PID+", 1).overshoot, 0.0);
  EXPECT_NEAR(cell(m2_plain, "PID+", 0).overshoot, 7.56, 0.2);
  EXPECT_NEAR(cell(m2_plain, "PID+", 1).overshoot, 6.20, 0.2);
}

TEST(ReproductionClaims, TheS2OvershootOfPdPidPdPlusNeedsALowerS2Damping) {
  // Thesis Table V: S2 overshoots 11.4 (PD), 15.3 (PID), 13.11 (PD+), 7.5 (PID+), 0 % (P-SatI-D).
  // Nominal model (S2 η = 0.191 s): 0 % for PD, PID, PD+. Lower damping on the whole plant
  // (mismatch damping_scale 0.3): PD and PD+ diverge (sampled derivative), PID 54.6 %, P-SatI-D
  // 49.6 % (against the thesis's 0). Lower damping of S2 alone, η = 0.1 s: PD 17.2, PD+ 25.2, PID+
  // 6.2, PID 0, P-SatI-D 0 %; η = 0.05 s: PID 15.2 % but PD+ 95 %, P-SatI-D 12.1 %. No single
  // damping gives the thesis's five values.
  const auto nominal = run("SI", 2);
  for (const std::string label : {"PD", "PID", "PD+"})
    EXPECT_EQ(cell(nominal, label, 1).overshoot, 0.0) << label;

  ExperimentSpec low = spec("SI", 2);
  low.mismatch.damping_scale = 0.3;
  const auto uniform = run(low, robot(2));
  EXPECT_EQ(find(uniform, "PD").status, CaseStatus::kDiverged);
  EXPECT_EQ(find(uniform, "PD+").status, CaseStatus::kDiverged);
  EXPECT_NEAR(cell(uniform, "PID", 1).overshoot, 54.6, 2.0);
  EXPECT_GT(cell(uniform, "P-SatI-D s_t", 1).overshoot, 40.0);

  const auto eta_01 = run(spec("SI", 2), sv2WithS2Eta(0.1));
  EXPECT_NEAR(cell(eta_01, "PD", 1).overshoot, 17.2, 1.0);
  EXPECT_NEAR(cell(eta_01, "PD+", 1).overshoot, 25.2, 1.0);
  EXPECT_NEAR(cell(eta_01, "PID+", 1).overshoot, 6.2, 1.0);
  EXPECT_EQ(cell(eta_01, "PID", 1).overshoot, 0.0);
  EXPECT_EQ(cell(eta_01, "P-SatI-D s_t", 1).overshoot, 0.0);

  const auto eta_005 = run(only(spec("SI", 2), {"PID", "PD+", "P-SatI-D s_t"}), sv2WithS2Eta(0.05));
  EXPECT_NEAR(cell(eta_005, "PID", 1).overshoot, 15.2, 1.0);
  EXPECT_GT(cell(eta_005, "PD+", 1).overshoot, 50.0);
  EXPECT_GT(cell(eta_005, "P-SatI-D s_t", 1).overshoot, 5.0);
}

TEST(ReproductionClaims, PSatIDOnM2NeedsMoreThanAFiveSecondRecord) {
  // The thesis does not give its record length. P-SatI-D on M2 enters the ±2 % band after
  // 5.34 / 5.11 s (s_t, S1 / S2; default, 10 s): the slow integral mode of a law without
  // elasticity compensation (its integral has to build K_aa q̄_a). On the 5 s `plain` record it
  // is "not settled" at −2.46 / −2.28 %; the thesis's 0.935 / 1.271 s is not reproduced.
  const auto rs = run("SI", 2);
  EXPECT_NEAR(ts(cell(rs, "P-SatI-D s_t", 0)), 5.338, 0.05);
  EXPECT_NEAR(ts(cell(rs, "P-SatI-D s_t", 1)), 5.110, 0.05);
  const auto plain = run("SI", 2, "plain");
  EXPECT_FALSE(cell(plain, "P-SatI-D s_t", 0).settled);
  EXPECT_NEAR(cell(plain, "P-SatI-D s_t", 0).steady_state_error, -2.463, 0.05);
}

TEST(ReproductionClaims, TheTwinsPdErrorOnSv1ImpliesASofterBendingThanTheModels) {
  // Thesis Table VI (SV1 hardware): PD 9.5 / 0.6 keeps −3.83 %. The nominal twin (stack path, the
  // hardware spec's PD) keeps −26.15 %, and the statics K_P (q̄ − q) = K q + G(q) on Δx hold at the
  // reached state to 2.4 % (the realised
  // torque is below the commanded one). Solving the same statics for the stiffness at
  // the thesis's error gives K_eff = (K_P · 0.2 · 0.0383 − G(q)) / q ≈ 0.47 N·m/rad against the
  // model's 3.385 (E I / L0 with E = 0.367 MPa), i.e. E ≈ 0.051 MPa.
  const Model& model = robot(1);
  ExperimentSpec s = spec("SI", 1);
  s.control_path = ControlPath::kStack;
  s.controllers.resize(1);
  s.controllers[0].label = "PD";
  s.controllers[0].law = "pd";
  s.controllers[0].kp = VectorX::Constant(1, 9.5);
  s.controllers[0].kd = VectorX::Constant(1, 0.6);
  const auto cases = expandCases(s);
  const CaseResult r = runCase(model, s, cases.at(0));
  ASSERT_TRUE(r.ok()) << r.message;
  const StepMetrics& dx = r.steps.at(0).coordinates.at(0);
  EXPECT_NEAR(dx.steady_state_error, -26.15, 0.3);
  const int col = r.log.column("q_S1_dx");
  ASSERT_GE(col, 0);
  VectorX q = VectorX::Zero(3);
  q[0] = r.log.at(r.log.rows - 1, col);
  const int col_dl = r.log.column("q_S1_dL");
  ASSERT_GE(col_dl, 0);
  q[2] = r.log.at(r.log.rows - 1, col_dl);
  Data data(model);
  const double g = computeGravity(model, data, q)[0];
  const double statics = model.stiffness[0] * q[0] + g;
  const int col_est = r.log.column("q_est_S1_dx");
  const int col_tau = r.log.column("tau_S1_dx");
  ASSERT_GE(col_est, 0);
  ASSERT_GE(col_tau, 0);
  const double q_est = r.log.at(r.log.rows - 1, col_est);
  const double tau = r.log.at(r.log.rows - 1, col_tau);
  // Measured: commanded τ = 0.4988 N·m ≈ K_P (q̄ − q_est) = 0.4990 (q_est 0.14767), the plant's
  // K q + G = 0.4869 N·m, 2.4 % below it: the tendon realisation of τ (not analysed here).
  EXPECT_NEAR(tau, 9.5 * (0.2 - q_est), 0.002);
  EXPECT_NEAR(statics / tau, 0.976, 0.01);

  VectorX q_thesis = VectorX::Zero(3);
  q_thesis[0] = 0.2 * (1.0 - 0.0383);
  const double g_thesis = computeGravity(model, data, q_thesis)[0];
  const double k_eff = (9.5 * 0.2 * 0.0383 - g_thesis) / q_thesis[0];
  EXPECT_NEAR(model.stiffness[0], 3.385, 0.005);
  EXPECT_NEAR(k_eff, 0.47, 0.02) << "G " << g_thesis;
  EXPECT_NEAR(0.367 * k_eff / model.stiffness[0], 0.051, 0.003);  // [MPa]
}

TEST(ReproductionClaims, PidOnM1CreepsInsideTheDeadband) {
  // Table IV: PID 0.323 % overshoot, peak 1.08 s. With the deadband (default) PID on M1 enters its
  // band at 1.154 s and then creeps inside the 1 mrad deadband (the P and I terms see zero error)
  // to 0.263 % beyond the target, reached at the end of the 10 s record (peak time 10 s);
  // without the features (plain) it has no overshoot and the peak time is the settling time.
  const StepMetrics features = cell(run("SI", 1), "PID");
  EXPECT_NEAR(features.settling_time, 1.154, 0.01);
  EXPECT_NEAR(features.overshoot, 0.263, 0.05);
  EXPECT_NEAR(features.peak_time, 10.0, 0.02);
  const StepMetrics plain = cell(run("SI", 1, "plain"), "PID");
  EXPECT_EQ(plain.overshoot, 0.0);
  EXPECT_NEAR(plain.peak_time, 1.154, 0.01);
}

}  // namespace
}  // namespace softshape::experiment
