// Experiment specs: `controller_defaults`, named `variants` and selectVariant; the built-in specs'
// controller features of the thesis (§IV-D: deadband, integral reset at the zero crossing) and
// their `plain` variant; the built-in SI runs with the features settle every integral controller.
#include <algorithm>
#include <cmath>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <limits>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/robot_file.hpp"

#include "builtin_model.hpp"

namespace softshape::experiment {
namespace {

using ::testing::HasSubstr;

using softshape::testing::builtinModel;

const char* kWithDefaults = R"(id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 2.0
snapshot_times: [0.5, 1.5]
controller_defaults: {deadband: [1.0e-3, 2.0e-3, 5.0e-5], reset_integral: true}
controllers:
  - {label: "PID", law: pid, kp: 16, kd: 2, ki: 11}
  - {label: "own", law: pidplus, kp: 15, kd: 0.5, ki: 10, deadband: 0.004, reset_integral: false}
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
variants:
  plain: {duration: 1.5, controller_defaults: {deadband: 0}}
  fast: {control_rate: 1000, control_path: stack, controller_defaults: {reset_integral: false}}
)";

ExperimentSpec parsed(const std::string& text) {
  auto spec = parseExperimentYaml(text, "v.yaml");
  EXPECT_TRUE(spec) << spec.error().message;
  return spec ? *spec : ExperimentSpec{};
}

std::string errorOf(const std::string& text) {
  auto spec = parseExperimentYaml(text, "bad.yaml");
  EXPECT_FALSE(spec);
  return spec ? std::string() : spec.error().message;
}

TEST(ExperimentSpecDefaults, ControllerDefaultsApplyUnlessTheControllerSetsTheKey) {
  const ExperimentSpec s = parsed(kWithDefaults);
  ASSERT_EQ(s.controllers.size(), 3u);
  EXPECT_TRUE(s.variant.empty());
  const ControllerSpec& pid = s.controllers[0];
  ASSERT_EQ(pid.deadband.size(), 3);
  EXPECT_DOUBLE_EQ(pid.deadband[0], 1.0e-3);
  EXPECT_DOUBLE_EQ(pid.deadband[1], 2.0e-3);
  EXPECT_DOUBLE_EQ(pid.deadband[2], 5.0e-5);
  EXPECT_TRUE(pid.reset_integral);
  // The controller's own keys win over the defaults.
  const ControllerSpec& own = s.controllers[1];
  ASSERT_EQ(own.deadband.size(), 1);
  EXPECT_DOUBLE_EQ(own.deadband[0], 0.004);
  EXPECT_FALSE(own.reset_integral);
  EXPECT_TRUE(s.controllers[2].reset_integral);  // PD+ has no integral: the flag does nothing
  // Without controller_defaults: no deadband, no reset (the built-in defaults).
  const ExperimentSpec bare = parsed(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controllers: [{law: pid, kp: 16, kd: 2, ki: 11}]
)");
  EXPECT_EQ(bare.controllers[0].deadband.size(), 0);
  EXPECT_FALSE(bare.controllers[0].reset_integral);
  EXPECT_TRUE(bare.variants.empty());
}

TEST(ExperimentSpecVariants, AVariantsOverridesReplaceTheBaseKeyByKey) {
  const ExperimentSpec base = parsed(kWithDefaults);
  ASSERT_EQ(base.variants.size(), 2u);
  EXPECT_EQ(base.variants[0].name, "plain");
  EXPECT_EQ(base.variants[1].name, "fast");

  auto plain = selectVariant(base, "plain");
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->variant, "plain");
  EXPECT_DOUBLE_EQ(plain->duration, 1.5);
  EXPECT_DOUBLE_EQ(plain->control_rate, 100.0);  // not overridden: the base's
  ASSERT_EQ(plain->controllers[0].deadband.size(), 1);
  EXPECT_DOUBLE_EQ(plain->controllers[0].deadband[0], 0.0);
  EXPECT_TRUE(plain->controllers[0].reset_integral);  // the variant leaves reset_integral as is
  EXPECT_DOUBLE_EQ(plain->controllers[1].deadband[0], 0.004);  // own key kept
  EXPECT_FALSE(plain->controllers[1].reset_integral);

  auto fast = selectVariant(base, "fast");
  ASSERT_TRUE(fast) << fast.error().message;
  EXPECT_DOUBLE_EQ(fast->duration, 2.0);
  EXPECT_DOUBLE_EQ(fast->control_rate, 1000.0);
  EXPECT_EQ(fast->control_path, ControlPath::kStack);
  EXPECT_FALSE(fast->controllers[0].reset_integral);
  EXPECT_FALSE(fast->controllers[2].reset_integral);
  EXPECT_EQ(fast->controllers[0].deadband.size(), 3);  // the base's default deadband stays

  // The base is not changed by a selection.
  EXPECT_DOUBLE_EQ(base.duration, 2.0);
  EXPECT_EQ(base.control_path, ControlPath::kTorque);
  EXPECT_TRUE(base.controllers[0].reset_integral);
}

TEST(ExperimentSpecVariants, AnUnknownVariantNamesTheSpecAndTheKnownOnes) {
  const ExperimentSpec base = parsed(kWithDefaults);
  auto unknown = selectVariant(base, "plan");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message,
            "v.yaml: variant 'plan': expected one of plain, fast (the variants the spec declares)");
  const ExperimentSpec none = parsed(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controllers: [{law: pd, kp: 1, kd: 1}]
)");
  auto missing = selectVariant(none, "plain");
  ASSERT_FALSE(missing);
  EXPECT_THAT(missing.error().message,
              HasSubstr("v.yaml: variant 'plain': the spec declares no variants"));
}

TEST(ExperimentSpecVariants, ErrorsNameTheFieldPathTheValueAndTheExpectation) {
  const std::string head = R"(id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
  - {time: 1.0, target: [0.1, 0.0, 0.0]}
duration: 2.0
controllers: [{law: pid, kp: 16, kd: 2, ki: 11}]
)";
  const std::string e =
      errorOf(head + R"(controller_defaults: {deadband: [1e-3, -2], reset_integral: 2}
variants:
  plain: {duration: 0.5, controller_defaults: {deadband: -1, reset: false}}
  slow: {control_rate: 0.5, control_path: motors, durration: 3}
  Loud: {}
  empty:
)");
  EXPECT_THAT(e,
              HasSubstr("bad.yaml:8:40: field 'controller_defaults.deadband[1]': value '-2': "
                        "expected a half-width >= 0 [rad on Δx, Δy; m on δL]"));
  EXPECT_THAT(e,
              HasSubstr("field 'controller_defaults.reset_integral': value '2': expected true or "
                        "false"));
  EXPECT_THAT(e,
              HasSubstr("bad.yaml:10:21: field 'variants.plain.duration': value '0.5': expected a "
                        "duration > 1 s (the last set-point's time)"));
  EXPECT_THAT(e,
              HasSubstr("field 'variants.plain.controller_defaults.deadband': value '-1': expected "
                        "a half-width >= 0 [rad on Δx, Δy; m on δL]"));
  EXPECT_THAT(e,
              HasSubstr("field 'variants.plain.controller_defaults.reset': unknown key 'reset': "
                        "expected one of deadband, reset_integral"));
  EXPECT_THAT(e,
              HasSubstr("field 'variants.slow.control_rate': value '0.5': expected a rate in [1, "
                        "10000] Hz"));
  EXPECT_THAT(e,
              HasSubstr("field 'variants.slow.control_path': value 'motors': expected one of "
                        "torque, stack"));
  EXPECT_THAT(e,
              HasSubstr("field 'variants.slow.durration': unknown key 'durration': expected one "
                        "of duration, control_rate, control_path, controller_defaults (did you "
                        "mean 'duration'?)"));
  EXPECT_THAT(e, HasSubstr("field 'variants': variant name 'Loud': expected a name of"));
  EXPECT_THAT(e, HasSubstr("field 'variants.empty': value (empty)"));
  // A variant's duration must still hold the base's snapshots; `variants` must be a map.
  EXPECT_THAT(errorOf(head + "snapshot_times: [1.8]\nvariants: {short: {duration: 1.5}}\n"),
              HasSubstr("field 'variants.short.duration': value '1.5': expected a duration >= "
                        "1.8 s (the last of snapshot_times)"));
  EXPECT_THAT(errorOf(head + "variants: [plain]\n"),
              HasSubstr("field 'variants': value (a list): expected a map from a variant name "
                        "to its overrides"));
  EXPECT_THAT(errorOf(head + "variants: {a: {duration: 3}, a: {duration: 4}}\n"),
              HasSubstr("field 'variants.a': duplicate"));
}

TEST(ExperimentSpecVariants, DeadbandsOfTheWrongLengthAreRefusedForTheModel) {
  const Model sv1 = builtinModel("sv1");
  EXPECT_TRUE(checkSpecForModel(parsed(kWithDefaults), sv1));
  const ExperimentSpec wrong = parsed(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controller_defaults: {deadband: [1e-3, 1e-3]}
controllers:
  - {law: pid, kp: 16, kd: 2, ki: 11, deadband: [1, 2, 3, 4]}
variants:
  plain: {controller_defaults: {deadband: [0, 0]}}
)");
  const Status s = checkSpecForModel(wrong, sv1);
  ASSERT_FALSE(s);
  EXPECT_THAT(s.message(),
              HasSubstr("v.yaml:6:49: field 'controllers[0].deadband': 4 entries: expected 1 or 3 "
                        "(S1.dx, S1.dy, S1.dL of sv1)"));
  EXPECT_THAT(s.message(),
              HasSubstr("v.yaml:4:33: field 'controller_defaults.deadband': 2 entries: expected "
                        "1 or 3"));
  EXPECT_THAT(s.message(),
              HasSubstr("v.yaml:8:43: field 'variants.plain.controller_defaults.deadband': 2 "
                        "entries: expected 1 or 3"));
}

bool isIntegralLaw(const std::string& law) {
  auto parsed_law = control::parseControlLaw(law);
  return parsed_law && control::hasIntegral(*parsed_law);
}

bool isSequence(const std::string& id) {
  return id == "M2D" || id == "M3D";
}

// Every built-in spec runs the thesis's controller features and declares `plain`, the settings
// without them: no deadband, no integral reset, 5 s single-set-point records.
TEST(ExperimentSpecVariants, BuiltinSpecsUseTheThesisFeaturesAndDeclarePlain) {
  for (int model : {1, 2}) {
    for (const auto& id : builtinExperimentIds()) {
      SCOPED_TRACE(id + " M" + std::to_string(model));
      auto spec = builtinExperiment(id, model);
      ASSERT_TRUE(spec) << spec.error().message;
      EXPECT_DOUBLE_EQ(spec->duration, isSequence(id) ? 12.0 : 10.0);
      EXPECT_DOUBLE_EQ(spec->control_rate, 100.0);
      for (const auto& c : spec->controllers) {
        ASSERT_EQ(c.deadband.size(), 3) << c.label;
        EXPECT_DOUBLE_EQ(c.deadband[0], 1.0e-3);
        EXPECT_DOUBLE_EQ(c.deadband[1], 1.0e-3);
        EXPECT_DOUBLE_EQ(c.deadband[2], 5.0e-5);
        if (isIntegralLaw(c.law)) {
          EXPECT_TRUE(c.reset_integral) << c.label;
        }
        EXPECT_FALSE(c.own_deadband || c.own_reset_integral) << c.label;  // all from the defaults
      }
      auto plain = selectVariant(*spec, "plain");
      ASSERT_TRUE(plain) << plain.error().message;
      EXPECT_DOUBLE_EQ(plain->duration, isSequence(id) ? 12.0 : 5.0);
      EXPECT_DOUBLE_EQ(plain->control_rate, 100.0);
      EXPECT_EQ(plain->control_path, spec->control_path);
      for (const auto& c : plain->controllers) {
        EXPECT_FALSE(c.reset_integral) << c.label;
        for (Index i = 0; i < c.deadband.size(); ++i) EXPECT_EQ(c.deadband[i], 0.0) << c.label;
      }
      const Model m = builtinModel(model == 1 ? "sv1" : "sv2");
      EXPECT_TRUE(checkSpecForModel(*spec, m));
      EXPECT_TRUE(checkSpecForModel(*plain, m));
    }
  }
}

/// The worst (largest) settling time over the segments of a case's single step; +inf when some
/// segment has not settled.
double worstSettlingTime(const CaseResult& r) {
  double worst = 0.0;
  for (const StepMetrics& m : r.segments.at(0)) {
    if (!m.settled) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, m.settling_time);
  }
  return worst;
}

// Regression guard: with the thesis's features (deadband, integral reset) the built-in SI runs
// settle every integral controller within its 10 s record. Measured (torque path, rosenbrock,
// seed 1; settling times S1 for M1, S1/S2 for M2, in s):
//   M1: PID 1.154, PID+ 0.441, P-SatI-D s_t 1.506, s_p 1.514
//   M2: PID 1.096/1.330, PID+ 0.674/0.935, P-SatI-D s_t 5.338/5.110, s_p 5.362/5.134
// The variant `plain` (no deadband, no reset, 5 s) leaves PID+ at 3.24 s on M1 and unsettled on M2
// (4.93/4.75 s on a 10 s record), so the PID+ bound below (1 s) fails without the features. The
// bounds are the measured worst segment + 0.05 s (a few control ticks, for other compilers'
// rounding); the steady-state error on M1 is at most the deadband: 1 mrad of the 0.2 rad step = 0.5
// %.
TEST(ExperimentSpecVariants, BuiltinSiWithTheThesisFeaturesSettlesEveryIntegralController) {
  struct Expectation {
    std::string label;
    double settling_time;
  };
  const std::vector<std::vector<Expectation>> measured{
      {{"PID", 1.154}, {"PID+", 0.441}, {"P-SatI-D s_t", 1.506}, {"P-SatI-D s_p", 1.514}},
      {{"PID", 1.330}, {"PID+", 0.935}, {"P-SatI-D s_t", 5.338}, {"P-SatI-D s_p", 5.362}}};
  for (int model : {1, 2}) {
    SCOPED_TRACE("SI M" + std::to_string(model));
    auto spec = builtinExperiment("SI", model);
    ASSERT_TRUE(spec) << spec.error().message;
    const Model m = builtinModel(model == 1 ? "sv1" : "sv2");
    CampaignOptions options;
    options.jobs = 2;
    const auto results = runCampaign(m, *spec, options);
    ASSERT_EQ(results.size(), spec->controllers.size());
    std::size_t checked = 0;
    for (const auto& r : results) {
      if (!isIntegralLaw(r.spec.controller.law)) continue;
      SCOPED_TRACE(r.spec.controller.label);
      ASSERT_TRUE(r.ok()) << r.message;
      ASSERT_EQ(r.segments.size(), 1u);
      const auto& table = measured[static_cast<std::size_t>(model - 1)];
      const auto e = std::find_if(table.begin(), table.end(), [&](const Expectation& x) {
        return x.label == r.spec.controller.label;
      });
      ASSERT_NE(e, table.end());
      const double ts = worstSettlingTime(r);
      EXPECT_LT(ts, e->settling_time + 0.05);
      EXPECT_GT(ts, e->settling_time - 0.05);
      if (model == 1) {
        EXPECT_LE(std::abs(r.segments[0][0].steady_state_error), 0.5 + 1e-3);
      }
      ++checked;
    }
    EXPECT_EQ(checked, 4u);
    // PID+ is the controller the features change most: without them it is much slower.
    auto plain = selectVariant(*spec, "plain");
    ASSERT_TRUE(plain);
    const auto plain_results = runCampaign(m, *plain, options);
    for (const auto& r : plain_results)
      if (r.spec.controller.law == "pidplus") {
        EXPECT_GT(worstSettlingTime(r), 3.0);
      }
  }
}

}  // namespace
}  // namespace softshape::experiment
