// Campaign runner: case expansion, a short run reaching its target, determinism independent of the
// number of jobs, failing cases reported without losing the others, the report table.
#include "softshape/experiment/runner.hpp"

#include <cmath>
#include <cstring>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <set>

#include "softshape/experiment/report.hpp"
#include "softshape/model/robot_file.hpp"

#include "builtin_model.hpp"

namespace softshape::experiment {
namespace {

/// Bit for bit (NaN columns included: NaN != NaN, so compare the representations).
bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

using ::testing::HasSubstr;

using softshape::testing::builtinModel;

ExperimentSpec parse(const std::string& text) {
  auto spec = parseExperimentYaml(text, "test.yaml");
  EXPECT_TRUE(spec) << spec.error().message;
  return spec ? *spec : ExperimentSpec{};
}

TEST(ExperimentRunner, ExpandsSweepsIntoCases) {
  auto spec = builtinExperiment("VP", 1);
  ASSERT_TRUE(spec);
  const auto cases = expandCases(*spec);
  ASSERT_EQ(cases.size(), 6u * 9u);
  EXPECT_EQ(cases[0].variation, "-20 %");
  EXPECT_EQ(cases[4].variation, "0 %");
  EXPECT_DOUBLE_EQ(cases[0].controller.kp[0], 32.0 * 0.8);
  EXPECT_DOUBLE_EQ(cases[8].controller.kp[0], 32.0 * 1.2);
  EXPECT_DOUBLE_EQ(cases[8].controller.kd[0], 3.0);  // only K_P varies
  std::set<std::uint64_t> seeds;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].index, i);
    seeds.insert(cases[i].seed);
  }
  EXPECT_EQ(seeds.size(), cases.size());
  EXPECT_NE(caseSeed(1, 0), caseSeed(2, 0));

  auto vp = builtinExperiment("Vp", 1);
  ASSERT_TRUE(vp);
  const auto p_cases = expandCases(*vp);
  ASSERT_EQ(p_cases.size(), 6u);
  EXPECT_EQ(p_cases[2].controller.p, 3);
  EXPECT_EQ(p_cases[2].variation, "p=3");

  auto mg = builtinExperiment("MG", 2);
  ASSERT_TRUE(mg);
  const auto g_cases = expandCases(*mg);
  ASSERT_EQ(g_cases.size(), 6u * 7u);
  EXPECT_DOUBLE_EQ(g_cases[3].reference[0].target[0], 0.4);
  EXPECT_EQ(g_cases[3].variation, "(0.4, 0)");
}

TEST(ExperimentRunner, MismatchScalesThePlant) {
  const Model model = builtinModel("sv1");
  const Model plant = applyMismatch(model, {1.5, 1.0, 2.0});
  EXPECT_NEAR(plant.stiffness[0], 1.5 * model.stiffness[0], 1e-12);
  EXPECT_NEAR(plant.segments[0].mass, 2.0 * model.segments[0].mass, 1e-15);
  EXPECT_NEAR(plant.damping[0], model.damping[0], 1e-15);
}

const char* kShortSi = R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
duration: 2.0
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
  - {label: "PID+", law: pidplus, kp: 15, kd: 0.5, ki: 10}
)";

TEST(ExperimentRunner, ShortSiCaseReachesItsTarget) {
  const Model model = builtinModel("sv1");
  const ExperimentSpec spec = parse(kShortSi);
  const auto cases = expandCases(spec);
  const CaseResult r = runCase(model, spec, cases[0]);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.steps.size(), 1u);
  const StepMetrics& dx = r.steps[0].coordinates[0];
  EXPECT_DOUBLE_EQ(dx.target, 0.2);
  EXPECT_TRUE(dx.settled);
  EXPECT_LT(std::abs(dx.steady_state_error), 0.5);  // % of the step: PD+ cancels K and G
  EXPECT_LT(dx.settling_time, 1.5);
  // The logged reference column is the target, the final Δx is at it.
  const int ref = r.log.column("ref_S1_dx");
  const int q = r.log.column("q_S1_dx");
  ASSERT_GE(ref, 0);
  ASSERT_GE(q, 0);
  EXPECT_DOUBLE_EQ(r.log.at(r.log.rows - 1, ref), 0.2);
  EXPECT_NEAR(r.log.at(r.log.rows - 1, q), 0.2, 2e-3);
  ASSERT_EQ(r.segments.size(), 1u);
  ASSERT_EQ(r.segments[0].size(), 1u);
  EXPECT_DOUBLE_EQ(r.segments[0][0].settling_time, dx.settling_time);  // Δy is a zero step
}

TEST(ExperimentRunner, DeterministicForASeedIndependentOfJobs) {
  const Model model = builtinModel("sv1");
  ExperimentSpec spec = parse(std::string(kShortSi) +
                              "noise: {angle_std: 2.0e-4, angle_rate_std: 1.0e-3}\nseed: 7\n"
                              "sweep: {kind: kp, levels: [-0.1, 0.1]}\n");
  spec.duration = 1.0;
  CampaignOptions one;
  one.jobs = 1;
  CampaignOptions two;
  two.jobs = 2;
  const auto a = runCampaign(model, spec, one);
  const auto b = runCampaign(model, spec, two);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(a[i].ok()) << a[i].message;
    EXPECT_TRUE(sameBits(a[i].log.values, b[i].log.values)) << "case " << i;
  }
  auto ta = makeExperimentTable(model, spec, a);
  auto tb = makeExperimentTable(model, spec, b);
  ASSERT_TRUE(ta);
  ASSERT_TRUE(tb);
  CsvOptions full;
  full.full_precision = true;
  EXPECT_EQ(renderCsv(*ta, full), renderCsv(*tb, full));
  // The noise matters (so the test would see a seed-dependent difference) ...
  spec.seed = 8;
  const auto c = runCampaign(model, spec, two);
  EXPECT_FALSE(sameBits(c[0].log.values, a[0].log.values));
  // ... and the ControlStack path (simulated IMU noise) is deterministic as well.
  spec.control_path = ControlPath::kStack;
  spec.duration = 0.5;
  const auto s1 = runCampaign(model, spec, one);
  const auto s2 = runCampaign(model, spec, two);
  ASSERT_EQ(s1.size(), s2.size());
  for (std::size_t i = 0; i < s1.size(); ++i) {
    ASSERT_TRUE(s1[i].ok()) << s1[i].message;
    EXPECT_TRUE(sameBits(s1[i].log.values, s2[i].log.values)) << "stack case " << i;
  }
}

TEST(ExperimentRunner, FailingCasesAreReportedWithoutLosingTheOthers) {
  const Model model = builtinModel("sv1");
  // Case 0: gains of the wrong size (setup error); case 1: K_D = 40 at 100 Hz is unstable in
  // discrete time (diverges); case 2: fine.
  const ExperimentSpec spec = parse(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
duration: 1.5
controllers:
  - {label: "bad", law: pd, kp: [1, 2], kd: 1}
  - {label: "unstable", law: pd, kp: 30, kd: 40}
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
)");
  CampaignOptions options;
  options.jobs = 2;
  std::size_t calls = 0;
  options.on_progress = [&](std::size_t done, std::size_t total) {
    ++calls;
    EXPECT_EQ(total, 3u);
    EXPECT_EQ(done, calls);
  };
  const auto results = runCampaign(model, spec, options);
  EXPECT_EQ(calls, 3u);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results[0].status, CaseStatus::kSetupError);
  EXPECT_THAT(results[0].message, HasSubstr("kp"));
  EXPECT_EQ(results[1].status, CaseStatus::kDiverged);
  EXPECT_THAT(results[1].message, HasSubstr("diverged"));
  EXPECT_GT(results[1].log.rows, 0);  // the log up to the divergence is kept
  ASSERT_TRUE(results[2].ok()) << results[2].message;
  EXPECT_TRUE(results[2].segments[0][0].settled);

  auto table = makeExperimentTable(model, spec, results);
  ASSERT_TRUE(table) << table.error().message;
  ASSERT_EQ(table->rows().size(), 3u);
  const std::string text = renderText(*table);
  EXPECT_THAT(text, HasSubstr("setup error"));
  EXPECT_THAT(text, HasSubstr("diverged"));
  const std::size_t status_col = table->columns().size() - 1;
  EXPECT_EQ(table->columns()[status_col].header, "Status");
  EXPECT_EQ(table->formatCell(2, status_col, "-"), "ok");
  // The failed rows keep their gains but no metrics.
  EXPECT_EQ(table->formatCell(1, 1, "-"), "30");
  EXPECT_EQ(table->formatCell(1, status_col - 1, "-"), "-");
}

TEST(ExperimentRunner, TheVirtualRigBackendAgreesWithTheSimulatedRobot) {
  // The same case on the emulated rig (real drivers over pseudo-terminals, real time) and on the
  // simulated robot in process: the step metrics agree within the rig's sensor quantisation
  // (IMU 2^-14 rad, 4096-count encoders) and its one-tick start offset.
  const Model model = builtinModel("sv1");
  ExperimentSpec spec = parse(std::string(kShortSi) + "control_path: stack\n");
  spec.duration = 1.5;
  spec.controllers.resize(1);  // PD+
  const auto cases = expandCases(spec);
  const CaseResult sim = runCase(model, spec, cases[0]);
  ASSERT_TRUE(sim.ok()) << sim.message;
  spec.backend = ExperimentBackend::kVirtual;
  const CaseResult rig = runCase(model, spec, cases[0]);
  ASSERT_TRUE(rig.ok()) << rig.message;
  ASSERT_GE(rig.log.column("goal_lsb_M1"), 0);  // the rig's own columns are in the case log
  const StepMetrics& a = sim.steps[0].coordinates[0];
  const StepMetrics& b = rig.steps[0].coordinates[0];
  EXPECT_NEAR(a.steady_state_error, b.steady_state_error, 0.5);  // % of a 0.2 rad step
  EXPECT_NEAR(a.settling_time, b.settling_time, 0.05);           // [s]
  EXPECT_EQ(rig.log.at(0, rig.log.column("t")), 0.0);
  // The torque path cannot run on a rig: refused with a message naming the path.
  spec.control_path = ControlPath::kTorque;
  const CaseResult refused = runCase(model, spec, cases[0]);
  EXPECT_EQ(refused.status, CaseStatus::kSetupError);
  EXPECT_NE(refused.message.find("stack path only"), std::string::npos) << refused.message;
}

TEST(ExperimentRunner, ControlStackPathReachesTheTargetThroughCurrents) {
  const Model model = builtinModel("sv1");
  ExperimentSpec spec = parse(std::string(kShortSi) + "control_path: stack\n");
  ASSERT_EQ(spec.control_path, ControlPath::kStack);
  const auto cases = expandCases(spec);
  const CaseResult r = runCase(model, spec, cases[0]);
  ASSERT_TRUE(r.ok()) << r.message;
  // Commands went through the motor model: the logged currents are multiples of the LSB quantum.
  const int i1 = r.log.column("i_cmd_M1");
  ASSERT_GE(i1, 0);
  const double unit = model.motors[0].current_unit;
  bool any_current = false;
  for (int row = 0; row < r.log.rows; ++row) {
    const double lsb = r.log.at(row, i1) / unit;
    EXPECT_NEAR(lsb, std::round(lsb), 1e-6);
    any_current = any_current || std::abs(lsb) >= 1.0;
  }
  EXPECT_TRUE(any_current);
  // The estimator's q follows the plant, and Δx reaches the target within the current quantum.
  const int est = r.log.column("q_est_S1_dx");
  ASSERT_GE(est, 0);
  const StepMetrics& dx = r.steps[0].coordinates[0];
  EXPECT_TRUE(dx.settled);
  EXPECT_LT(std::abs(dx.steady_state_error), 2.0);
  EXPECT_NEAR(
      r.log.at(r.log.rows - 1, est), r.log.at(r.log.rows - 1, r.log.column("q_S1_dx")), 2e-3);
}

TEST(ExperimentRunner, PassiveTargetsOnSv2GiveOneColumnPerSegment) {
  const Model model = builtinModel("sv2");
  const ExperimentSpec spec = parse(R"(id: T
robot: sv2
targets: passive
reference: [{time: 0, target: [0.3, 0]}]
duration: 2.5
controllers:
  - {label: "PD+", law: pdplus, kp: 47, kd: 2}
)");
  const auto results = runCampaign(model, spec, {});
  ASSERT_EQ(results.size(), 1u);
  ASSERT_TRUE(results[0].ok()) << results[0].message;
  ASSERT_EQ(results[0].segments[0].size(), 2u);
  // S2 (passive) is driven to q_u = 0.3 through S1.
  const int s2 = model.unactuated_indices[0];
  EXPECT_NEAR(
      results[0].steps[0].coordinates[static_cast<std::size_t>(s2)].steady_state_value, 0.3, 0.01);
  auto table = makeExperimentTable(model, spec, results);
  ASSERT_TRUE(table);
  EXPECT_THAT(table->flatHeader(5), HasSubstr("S1"));
  EXPECT_THAT(table->flatHeader(6), HasSubstr("S2"));
}

}  // namespace
}  // namespace softshape::experiment
