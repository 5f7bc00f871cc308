// Campaigns: factor paths (spec, controller, reference, robot file) reach the run, Monte-Carlo
// draws are reproducible and follow their distributions, a case alone equals the same case in the
// campaign, case records round-trip exactly, fingerprints tell campaigns apart, bad paths are
// refused with the valid ones listed.
#include "softshape/experiment/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <numbers>

#include "softshape/experiment/report.hpp"
#include "softshape/model/robot_file.hpp"

#include "builtin_model.hpp"

namespace softshape::experiment {
namespace {

using ::testing::HasSubstr;

using softshape::testing::builtinModel;

ExperimentSpec parse(const std::string& text) {
  auto spec = parseExperimentYaml(text, "c.yaml");
  EXPECT_TRUE(spec) << spec.error().message;
  return spec ? *spec : ExperimentSpec{};
}

/// A 2 s SV1 step with one PD controller and the given campaign block.
std::string pdSpec(const std::string& campaign, const std::string& extra = {}) {
  return "id: C\nrobot: sv1\nreference:\n  - {time: 0.0, target: [0.2, 0.0, 0.0]}\n"
         "duration: 2.0\nseed: 3\ncontrollers:\n  - {label: PD, law: pd, kp: 5, kd: 0.5}\n" +
         extra + "campaign:\n" + campaign;
}

/// |e_ss| [%] of S1.dx in a finished case.
double error(const CaseResult& r) {
  EXPECT_TRUE(r.ok()) << r.message;
  if (!r.ok()) return NAN;
  return std::abs(r.steps.at(0).coordinates.at(0).steady_state_error);
}

TEST(Campaign, GridOverARobotFieldVariesThePlantAndAStifferPlantLeavesALargerPdError) {
  const Model model = builtinModel("sv1");
  const auto spec = parse(
      pdSpec("  grid:\n    - {path: \"plant.segments[0].youngs_modulus\", values: [0.2e6, 0.367e6, "
             "0.8e6]}\n"));
  ASSERT_TRUE(checkCampaignPaths(spec));
  const auto results = runCampaign(model, spec, {.jobs = 1});
  ASSERT_EQ(results.size(), 3u);
  // PD keeps the error the statics give: K_P e = K q + G, so a stiffer plant stays further short.
  // The relative error |e| = K/(K_P + K) (gravity aside) grows with K.
  EXPECT_LT(error(results[0]), error(results[1]));
  EXPECT_LT(error(results[1]), error(results[2]));
  // The sidecar metadata names the varied field and the value of the case.
  const auto meta = caseMetadata(model, spec, results[2].spec);
  EXPECT_DOUBLE_EQ(meta.at("factors").at("plant.segments[0].youngs_modulus").get<double>(), 0.8e6);
  // plant.* leaves the controller's model nominal; the plant's bending stiffness scales with E.
  const auto models = caseModels(model, spec, results[2].spec);
  ASSERT_TRUE(models) << models.error().message;
  EXPECT_DOUBLE_EQ(models->nominal.stiffness(0, 0), model.stiffness(0, 0));
  EXPECT_NEAR(models->plant.stiffness(0, 0), model.stiffness(0, 0) * 0.8e6 / 0.367e6, 1e-9);
}

TEST(Campaign, RobotPrefixVariesPlantAndControllerModelAlike) {
  const Model model = builtinModel("sv1");
  const auto spec =
      parse(pdSpec("  grid:\n    - {path: \"robot.segments[0].mass\", values: [0.5]}\n"));
  const auto cases = expandCases(spec);
  ASSERT_EQ(cases.size(), 1u);
  const auto models = caseModels(model, spec, cases[0]);
  ASSERT_TRUE(models) << models.error().message;
  EXPECT_DOUBLE_EQ(models->nominal.segments[0].mass, 0.5);
  EXPECT_DOUBLE_EQ(models->plant.segments[0].mass, 0.5);
}

TEST(Campaign, ControllerAndSensorFactorsReachTheRun) {
  const Model model = builtinModel("sv1");
  const auto spec =
      parse(pdSpec("  grid:\n    - {path: \"controllers[*].kp\", values: [5, 20]}\n"
                   "    - {path: noise.angle_std, values: [0, 0.01]}\n"));
  const auto cases = expandCases(spec);
  ASSERT_EQ(cases.size(), 4u);  // first axis slowest
  EXPECT_DOUBLE_EQ(cases[0].controller.kp[0], 5.0);
  EXPECT_DOUBLE_EQ(cases[3].controller.kp[0], 20.0);
  EXPECT_DOUBLE_EQ(cases[1].factor_values[1], 0.01);
  const auto results = runCampaign(model, spec, {.jobs = 2});
  // A higher K_P leaves PD a smaller error (no noise: cases 0 and 2).
  EXPECT_GT(error(results[0]), error(results[2]));
  // The noise reaches the controller: the commanded torques differ from the noiseless run.
  const int tau = results[0].log.column("tau_S1_dx");
  ASSERT_GE(tau, 0);
  bool differs = false;
  for (int i = 0; i < results[0].log.rows && i < results[1].log.rows; ++i)
    differs = differs || results[0].log.at(i, tau) != results[1].log.at(i, tau);
  EXPECT_TRUE(differs);
  const auto meta = caseMetadata(model, spec, results[1].spec);
  EXPECT_DOUBLE_EQ(meta.at("noise").at("angle_std").get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(meta.at("gains").at("kp").at(0).get<double>(), 5.0);
}

TEST(Campaign, ZippedListsStepTogether) {
  const auto spec = parse(pdSpec(
      "  grid:\n    - zip:\n        - {path: \"controllers[0].kd\", values: [0.1, 0.2, 0.3]}\n"
      "        - {path: duration, values: [1.5, 2.5, 3.5]}\n"));
  const auto cases = expandCases(spec);
  ASSERT_EQ(cases.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(cases[i].controller.kd[0], 0.1 * static_cast<double>(i + 1));
    auto s = caseExperimentSpec(spec, cases[i]);
    ASSERT_TRUE(s);
    EXPECT_DOUBLE_EQ(s->duration, 1.5 + static_cast<double>(i));
  }
  auto bad = parseExperimentYaml(
      pdSpec("  grid:\n    - zip:\n        - {path: duration, values: [1.5, 2.5]}\n"
             "        - {path: rtol, values: [1e-5]}\n"),
      "c.yaml");
  ASSERT_FALSE(bad);
  EXPECT_THAT(bad.error().message, HasSubstr("zipped lists of one length"));
}

TEST(Campaign, MonteCarloDrawsAreReproducibleAndCaseKAloneEqualsCaseKInTheCampaign) {
  const Model model = builtinModel("sv1");
  const auto spec = parse(pdSpec(
      "  random:\n    - {path: mismatch.stiffness_scale, dist: lognormal, median: 1, sigma: 0.3}\n"
      "    - {path: noise.angle_std, dist: uniform, low: 0, high: 0.002}\n  draws: 6\n"));
  const auto a = expandCases(spec);
  const auto b = expandCases(spec);
  ASSERT_EQ(a.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].factor_values, b[i].factor_values);
  EXPECT_NE(a[0].factor_values, a[1].factor_values);
  ExperimentSpec other = spec;
  other.seed = 4;
  EXPECT_NE(expandCases(other)[0].factor_values, a[0].factor_values);

  const auto campaign = runCampaign(model, spec, {.jobs = 2});
  CampaignOptions one;
  one.jobs = 1;
  one.indices = {4};
  const auto alone = runCampaign(model, spec, one);
  ASSERT_EQ(alone.size(), 1u);
  EXPECT_EQ(alone[0].spec.index, 4u);
  EXPECT_EQ(caseRecord(alone[0]), caseRecord(campaign[4]));
  // Bit for bit (NaN columns included: compare the representations).
  const auto& x = alone[0].log.values;
  const auto& y = campaign[4].log.values;
  ASSERT_EQ(x.size(), y.size());
  EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0);
}

TEST(Campaign, ControllersMeetTheSameDraws) {
  const auto spec = parse(
      "id: C\nrobot: sv1\nreference:\n  - {time: 0.0, target: [0.2, 0.0, 0.0]}\nduration: 2\n"
      "controllers:\n  - {law: pd, kp: 5, kd: 0.5}\n  - {law: pdplus, kp: 5, kd: 0.5}\n"
      "campaign:\n  random:\n    - {path: mismatch.mass_scale, dist: uniform, low: 0.5, high: "
      "1.5}\n  draws: 3\n");
  const auto cases = expandCases(spec);
  ASSERT_EQ(cases.size(), 6u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(cases[k].factor_values, cases[k + 3].factor_values);
    EXPECT_EQ(cases[k].scenario, cases[k + 3].scenario);
    EXPECT_NE(cases[k].seed, cases[k + 3].seed);  // the noise seeds stay per case
  }
}

struct Moments {
  double mean, variance;
};

Moments sample(const FactorSpec& f, int n) {
  double sum = 0.0, sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = drawFactor(f, drawSeed(11, static_cast<std::size_t>(i)));
    sum += x;
    sq += x * x;
  }
  const double mean = sum / n;
  return {mean, sq / n - mean * mean};
}

/// The sample mean within 4 σ/√n of the distribution's mean, the variance within 10 %.
void expectMoments(const FactorSpec& f, double mean, double variance) {
  constexpr int kN = 10000;
  const Moments m = sample(f, kN);
  EXPECT_NEAR(m.mean, mean, 4.0 * std::sqrt(variance / kN)) << toString(f.dist);
  EXPECT_NEAR(m.variance, variance, 0.1 * variance) << toString(f.dist);
}

TEST(Campaign, DistributionsHaveTheirDocumentedMoments) {
  FactorSpec u;
  u.dist = Distribution::kUniform;
  u.low = 2.0;
  u.high = 5.0;
  expectMoments(u, 3.5, 9.0 / 12.0);

  FactorSpec n;
  n.dist = Distribution::kNormal;
  n.mean = -1.0;
  n.std = 0.5;
  expectMoments(n, -1.0, 0.25);

  FactorSpec l;
  l.dist = Distribution::kLogNormal;
  l.median = 2.0;
  l.sigma = 0.25;
  const double s2 = l.sigma * l.sigma;
  expectMoments(l, 2.0 * std::exp(s2 / 2), (std::exp(s2) - 1.0) * 4.0 * std::exp(s2));

  // N(0, 1) on [-0.5, 2]: mean (φ(α) − φ(β))/Z, variance 1 + (αφ(α) − βφ(β))/Z − mean².
  FactorSpec t;
  t.dist = Distribution::kTruncatedNormal;
  t.mean = 0.0;
  t.std = 1.0;
  t.low = -0.5;
  t.high = 2.0;
  const auto phi = [](double x) { return std::exp(-x * x / 2) / std::sqrt(2 * std::numbers::pi); };
  const auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  const double z = cdf(2.0) - cdf(-0.5);
  const double mean = (phi(-0.5) - phi(2.0)) / z;
  const double var = 1.0 + (-0.5 * phi(-0.5) - 2.0 * phi(2.0)) / z - mean * mean;
  expectMoments(t, mean, var);
  for (int i = 0; i < 1000; ++i) {
    const double x = drawFactor(t, drawSeed(5, static_cast<std::size_t>(i)));
    ASSERT_GE(x, -0.5);
    ASSERT_LE(x, 2.0);
  }
}

TEST(Campaign, CaseRecordsRoundTripExactly) {
  const Model model = builtinModel("sv1");
  auto spec = parse(pdSpec("  grid:\n    - {path: mismatch.damping_scale, values: [0.5, 1]}\n",
                           "control_path: stack\n"));
  const auto results = runCampaign(model, spec, {.jobs = 2});
  ASSERT_EQ(results.size(), 2u);
  std::vector<CaseResult> back;
  for (const auto& r : results) {
    auto b = caseFromRecord(nlohmann::json::parse(caseRecord(r).dump()), r.spec);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(caseRecord(*b), caseRecord(r));
    back.push_back(std::move(*b));
  }
  auto t1 = makeExperimentTable(model, spec, results);
  auto t2 = makeExperimentTable(model, spec, back);
  ASSERT_TRUE(t1 && t2);
  EXPECT_EQ(renderCsv(*t1), renderCsv(*t2));
  EXPECT_EQ(casesCsv(model, spec, results), casesCsv(model, spec, back));
  EXPECT_EQ(factorsCsv(model, spec, results), factorsCsv(model, spec, back));
}

TEST(Campaign, FingerprintsTellCampaignsApart) {
  const auto a = parse(pdSpec("  grid:\n    - {path: rtol, values: [1e-5, 1e-6]}\n"));
  auto b = a;
  EXPECT_EQ(campaignFingerprint(a), campaignFingerprint(b));
  b.seed = 99;
  EXPECT_NE(campaignFingerprint(a), campaignFingerprint(b));
  b = a;
  b.campaign.factors[0].values[1] = 1e-7;
  EXPECT_NE(campaignFingerprint(a), campaignFingerprint(b));
  b = a;
  b.robot = "sv2";
  EXPECT_NE(campaignFingerprint(a), campaignFingerprint(b));
}

TEST(Campaign, AMissingPathIsRefusedWithTheValidFields) {
  auto spec =
      parse(pdSpec("  grid:\n    - {path: \"plant.segments[3].youngs_modulus\", values: [1]}\n"));
  const Status s = checkCampaignPaths(spec);
  ASSERT_FALSE(s);
  EXPECT_THAT(s.message(), HasSubstr("c.yaml:11:14: field 'campaign.grid[0].path'"));
  EXPECT_THAT(s.message(), HasSubstr("'plant.segments[3].youngs_modulus'"));
  EXPECT_THAT(s.message(), HasSubstr("no such numeric field of robot sv1"));
  EXPECT_THAT(s.message(), HasSubstr("plant.segments[0].youngs_modulus"));
  EXPECT_THAT(s.message(), HasSubstr("plant.tendons[0].offset[0]"));

  auto bad =
      parseExperimentYaml(pdSpec("  grid:\n    - {path: gains.kp, values: [1]}\n"), "c.yaml");
  ASSERT_FALSE(bad);
  EXPECT_THAT(bad.error().message, HasSubstr("c.yaml:11:14: field 'campaign.grid[0].path'"));
  EXPECT_THAT(bad.error().message, HasSubstr("'gains.kp'"));
  EXPECT_THAT(bad.error().message, HasSubstr("mismatch.stiffness_scale"));
  EXPECT_THAT(bad.error().message, HasSubstr("controllers[0].kp|kd|ki|deadband|p"));

  auto sweep = parseExperimentYaml(
      pdSpec("  grid:\n    - {path: rtol, values: [1e-5]}\n", "sweep: {kind: kp, levels: [0]}\n"),
      "c.yaml");
  ASSERT_FALSE(sweep);
  EXPECT_THAT(sweep.error().message, HasSubstr("no campaign with a sweep"));
}

TEST(Campaign, CriteriaDecideThePassFractionAndTheWorstCase) {
  const Model model = builtinModel("sv1");
  const auto spec =
      parse(pdSpec("  grid:\n    - {path: \"controllers[0].kp\", values: [2, 40]}\n"
                   "  criteria: {steady_state_error: 20, overshoot: 50}\n"));
  const auto results = runCampaign(model, spec, {.jobs = 2});
  ASSERT_EQ(results.size(), 2u);
  const auto summary = robustnessSummary(model, spec, results);
  const auto& pd = summary.at("controllers").at(0);
  EXPECT_EQ(pd.at("cases").get<int>(), 2);
  // K_P = 2 against K = 3.4 N·m/rad leaves more than half the step; K_P = 40 under 20 %.
  EXPECT_GT(error(results[0]), 20.0);
  EXPECT_EQ(casePasses(spec, results[0]), false);
  EXPECT_EQ(pd.at("worst").at("index").get<int>(), 0);
  EXPECT_DOUBLE_EQ(pd.at("worst").at("factors").at("controllers[0].kp").get<double>(), 2.0);
}

TEST(Campaign, TendonOffsetMismatchActsOnTheStackPathOnly) {
  const Model model = builtinModel("sv1");
  for (const char* path : {"stack", "torque"}) {
    const auto spec =
        parse(pdSpec("  grid:\n    - {path: mismatch.tendon_offset_scale, values: [0.8, 1.0]}\n",
                     std::string("control_path: ") + path + "\n"));
    const auto results = runCampaign(model, spec, {.jobs = 2});
    ASSERT_EQ(results.size(), 2u);
    if (std::string(path) == "stack") {
      // Shorter moment arms than the allocation assumes: less torque, PD stays further short.
      EXPECT_GT(error(results[0]), error(results[1]) + 1.0);
    } else {
      EXPECT_EQ(error(results[0]), error(results[1]));  // no tendons on the torque path
    }
  }
}

TEST(Campaign, TheJournalKeepsFinishedCasesAndRefusesAnotherCampaign) {
  const std::string dir = ::testing::TempDir() + "campaign_journal/sv1/c";
  const std::string path = CaseJournal::pathFor(dir);
  EXPECT_THAT(path, HasSubstr("campaign_journal/sv1/.c.journal.jsonl"));
  {
    auto j = CaseJournal::open(path, "00000000000000aa", false);
    ASSERT_TRUE(j) << j.error().message;
    ASSERT_TRUE(j->append({{"index", 3}, {"status", "ok"}}));
    ASSERT_TRUE(j->append({{"index", 4}, {"status", "not run"}}));
  }
  {
    // A record cut short by a kill is skipped.
    std::FILE* f = std::fopen(path.c_str(), "a");
    ASSERT_NE(f, nullptr);
    std::fputs("{\"index\": 5, \"sta", f);
    std::fclose(f);
  }
  auto again = CaseJournal::open(path, "00000000000000aa", true);
  ASSERT_TRUE(again) << again.error().message;
  ASSERT_EQ(again->loaded().size(), 1u);  // case 3; 4 was not run, 5 is cut short
  EXPECT_EQ(again->loaded()[0].first, 3u);
  auto other = CaseJournal::open(path, "00000000000000bb", true);
  ASSERT_FALSE(other);
  EXPECT_THAT(other.error().message, HasSubstr("journal of another campaign"));
  again->remove();
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Campaign, ShardsPartitionTheCases) {
  for (const std::size_t n : {1u, 2u, 3u, 7u}) {
    std::vector<int> seen(20, 0);
    for (std::size_t i = 0; i < n; ++i)
      for (const auto k : shardIndices(20, Shard{i, n})) ++seen[k];
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; })) << n;
  }
  EXPECT_TRUE(parseShard("2/7"));
  EXPECT_FALSE(parseShard("7/7"));
  EXPECT_FALSE(parseShard("x"));
  EXPECT_THAT(parseShard("3/0").error().message, HasSubstr("expected i/N with 0 <= i < N"));
}

}  // namespace
}  // namespace softshape::experiment
