// Experiment spec parser: built-in specs, defaults from the thesis's tables, error messages.
#include "softshape/experiment/spec.hpp"

#include <filesystem>
#include <fstream>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "softshape/model/robot_file.hpp"
#include "softshape/sim/integrator.hpp"

namespace softshape::experiment {
namespace {

using ::testing::HasSubstr;

const char* kMinimal = R"(id: T
robot: sv1
reference:
  - {time: 0.0, target: [0.2, 0.0, 0.0]}
duration: 2.0
controllers:
  - {label: "PD+", law: pdplus, kp: 21, kd: 1}
)";

TEST(ExperimentSpec, MinimalSpecParsesWithDefaults) {
  auto spec = parseExperimentYaml(kMinimal, "t.yaml");
  ASSERT_TRUE(spec) << spec.error().message;
  EXPECT_EQ(spec->id, "T");
  EXPECT_EQ(spec->robot, "sv1");
  ASSERT_EQ(spec->reference.size(), 1u);
  EXPECT_DOUBLE_EQ(spec->reference[0].target[0], 0.2);
  EXPECT_DOUBLE_EQ(spec->control_rate, 100.0);
  EXPECT_EQ(spec->sweep.kind, SweepKind::kNone);
  EXPECT_EQ(spec->sweep.size(), 1u);
  ASSERT_EQ(spec->controllers.size(), 1u);
  EXPECT_EQ(spec->controllers[0].label, "PD+");
  EXPECT_DOUBLE_EQ(spec->controllers[0].kp[0], 21.0);
  EXPECT_EQ(spec->controllers[0].ki.size(), 0);
}

// Well-formed nonsense is refused before anything runs: a snapshot after the end of the run, and a
// target whose length does not fit the robot (checked against the Model, naming file:line:col).
TEST(ExperimentSpec, SnapshotsAfterTheRunAndTargetsOfTheWrongLengthAreRefused) {
  const std::string late = std::string(kMinimal) + "snapshot_times: [0.5, 1e9]\n";
  auto spec = parseExperimentYaml(late, "t.yaml");
  ASSERT_FALSE(spec);
  EXPECT_THAT(spec.error().message,
              HasSubstr("t.yaml:8:23: field 'snapshot_times[1]': value '1e9': expected a time in "
                        "[0, 2] s (the duration)"));

  const Model sv1 = buildModel(loadRobot("sv1").value()).value();
  const Model sv2 = buildModel(loadRobot("sv2").value()).value();
  auto ok = parseExperimentYaml(kMinimal, "t.yaml");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(checkSpecForModel(*ok, sv1));
  // sv2 has 5 coordinates, 3 of them actuated: the 3-entry target fits; 2 passive ones do not.
  EXPECT_TRUE(checkSpecForModel(*ok, sv2));
  ExperimentSpec passive = *ok;
  passive.target_coordinates = TargetCoordinates::kPassive;
  const Status wrong = checkSpecForModel(passive, sv2);
  ASSERT_FALSE(wrong);
  EXPECT_THAT(wrong.message(),
              HasSubstr("t.yaml:4:25: field 'reference[0].target': 3 entries: expected 2 entries "
                        "(S2.dx, S2.dy of sv2, targets: passive)"));
}

TEST(ExperimentSpec, IntegratorToleranceIsASpecField) {
  auto defaults = parseExperimentYaml(kMinimal, "t.yaml");
  ASSERT_TRUE(defaults) << defaults.error().message;
  EXPECT_DOUBLE_EQ(defaults->rtol, 1e-5);
  auto tight = parseExperimentYaml(std::string(kMinimal) + "rtol: 1e-8\n", "t.yaml");
  ASSERT_TRUE(tight) << tight.error().message;
  EXPECT_DOUBLE_EQ(tight->rtol, 1e-8);
  for (const char* bad : {"rtol: 2\n", "rtol: 0\n", "rtol: 1e-20\n"}) {
    auto r = parseExperimentYaml(std::string(kMinimal) + bad, "t.yaml");
    ASSERT_FALSE(r) << bad;
    EXPECT_THAT(r.error().message, HasSubstr("t.yaml:8:7: field 'rtol': value")) << bad;
  }
}

// The spec accepts exactly the integrators the simulator has (its list names each of them).
TEST(ExperimentSpec, AcceptsEverySimulatorIntegrator) {
  std::string names(sim::integratorNameList());
  int accepted = 0;
  for (std::size_t start = 0; start < names.size();) {
    std::size_t end = names.find(", ", start);
    if (end == std::string::npos) end = names.size();
    std::string name = names.substr(start, end - start);
    if (const auto space = name.find(' '); space != std::string::npos) name.resize(space);
    ASSERT_TRUE(sim::integratorFromName(name).has_value()) << name;
    auto r = parseExperimentYaml(std::string(kMinimal) + "integrator: " + name + "\n", "t.yaml");
    ASSERT_TRUE(r) << name << ": " << r.error().message;
    EXPECT_EQ(r->integrator, name);
    ++accepted;
    start = end + 2;
  }
  EXPECT_EQ(accepted, 6);
  auto bad = parseExperimentYaml(std::string(kMinimal) + "integrator: radau\n", "t.yaml");
  ASSERT_FALSE(bad);
  EXPECT_THAT(bad.error().message, HasSubstr("integrator"));
}

TEST(ExperimentSpec, ARelativeRobotPathIsRelativeToTheSpecFile) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("spec_dir_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "robots");
  const auto write = [](const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
  };
  std::string file_spec = kMinimal;
  file_spec.replace(file_spec.find("robot: sv1"), 10, "robot: robots/mine.yaml");
  write(dir / "with_file.yaml", file_spec);
  write(dir / "builtin.yaml", kMinimal);
  auto with_file = parseExperimentFile((dir / "with_file.yaml").string());
  ASSERT_TRUE(with_file) << with_file.error().message;
  EXPECT_EQ(with_file->robot, (dir / "robots" / "mine.yaml").lexically_normal().string());
  auto builtin = parseExperimentFile((dir / "builtin.yaml").string());
  ASSERT_TRUE(builtin) << builtin.error().message;
  EXPECT_EQ(builtin->robot, "sv1");
  std::filesystem::remove_all(dir);
}

TEST(ExperimentSpec, BuiltinsFollowTableIIIAndTheThesisGains) {
  for (int variant : {1, 2}) {
    for (const auto& id : builtinExperimentIds()) {
      auto spec = builtinExperiment(id, variant);
      ASSERT_TRUE(spec) << id << " M" << variant << ": " << spec.error().message;
      EXPECT_EQ(spec->id, id);
      EXPECT_EQ(spec->robot, variant == 1 ? "sv1" : "sv2");
      const std::size_t expected_controllers = id == "SI" || id == "MG" || id == "VP" ? 6u
                                               : id == "VI"                           ? 4u
                                               : id == "Vp"                           ? 1u
                                                                                      : 3u;
      EXPECT_EQ(spec->controllers.size(), expected_controllers) << id;
      if (id == "VP" || id == "VI") {
        ASSERT_EQ(spec->sweep.levels.size(), 9u);
        EXPECT_DOUBLE_EQ(spec->sweep.levels.front(), -0.20);
        EXPECT_DOUBLE_EQ(spec->sweep.levels.back(), 0.20);
      }
    }
  }
  auto m1 = builtinExperiment("SI", 1);
  ASSERT_TRUE(m1);
  // Table IV: PD 32/3, PID+ 15/0.5/10, P-SatI-D s_p 15/1/11 with p = 2.
  EXPECT_DOUBLE_EQ(m1->controllers[0].kp[0], 32.0);
  EXPECT_DOUBLE_EQ(m1->controllers[0].kd[0], 3.0);
  EXPECT_DOUBLE_EQ(m1->controllers[3].kd[0], 0.5);
  EXPECT_DOUBLE_EQ(m1->controllers[3].ki[0], 10.0);
  EXPECT_EQ(m1->controllers[5].law, "psatid-poly");
  EXPECT_EQ(m1->controllers[5].p, 2);
  // Table V: PD 52/3, PID+ 10/1/5; M2 targets the passive segment at q_u = (0.3, 0).
  auto m2 = builtinExperiment("SI", 2);
  ASSERT_TRUE(m2);
  EXPECT_DOUBLE_EQ(m2->controllers[0].kp[0], 52.0);
  EXPECT_DOUBLE_EQ(m2->controllers[3].kp[0], 10.0);
  EXPECT_EQ(m2->target_coordinates, TargetCoordinates::kPassive);
  EXPECT_DOUBLE_EQ(m2->reference[0].target[0], 0.3);
  auto mg2 = builtinExperiment("MG", 2);
  ASSERT_TRUE(mg2);
  EXPECT_EQ(mg2->sweep.goals.size(), 7u);  // Table III: 7 goals on SV2, 5 on SV1
  auto mg1 = builtinExperiment("MG", 1);
  ASSERT_TRUE(mg1);
  EXPECT_EQ(mg1->sweep.goals.size(), 5u);
}

TEST(ExperimentSpec, UnknownIdOrVariantIsAnError) {
  EXPECT_FALSE(builtinExperiment("XX", 1));
  EXPECT_FALSE(builtinExperiment("SI", 3));
  auto e = builtinExperiment("si", 1);
  ASSERT_FALSE(e);
  EXPECT_THAT(e.error().message, HasSubstr("SI, M2D, M3D, MG, VP, VI, Vp"));
}

std::string errorOf(const std::string& text) {
  auto spec = parseExperimentYaml(text, "bad.yaml");
  EXPECT_FALSE(spec);
  return spec ? std::string() : spec.error().message;
}

TEST(ExperimentSpec, UnknownKeyNamesFileLineAndField) {
  std::string text = kMinimal;
  text += "durration: 3\n";
  const std::string e = errorOf(text);
  EXPECT_THAT(e, HasSubstr("bad.yaml:8:1: field 'durration': unknown key 'durration'"));
  EXPECT_THAT(e, HasSubstr("expected one of"));
  EXPECT_THAT(e, HasSubstr("(did you mean 'duration'?)"));
}

TEST(ExperimentSpec, BadGainNamesFieldValueAndExpectation) {
  const std::string e = errorOf(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
duration: 2
controllers:
  - {law: pd, kp: -1, kd: 1}
)");
  EXPECT_THAT(e, HasSubstr("bad.yaml:6:"));
  EXPECT_THAT(e, HasSubstr("field 'controllers[0].kp': value '-1': expected a finite number > 0"));
}

TEST(ExperimentSpec, LawErrors) {
  EXPECT_THAT(errorOf(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controllers: [{law: pd, kp: 1, kd: 1, ki: 2}]
)"),
              HasSubstr("field 'controllers[0].ki'"));
  EXPECT_THAT(errorOf(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controllers: [{law: pidd, kp: 1, kd: 1}]
)"),
              HasSubstr("field 'controllers[0].law': value 'pidd': expected one of pd, pid"));
  EXPECT_THAT(errorOf(R"(id: T
robot: sv1
reference: [{time: 0, target: [0.2, 0, 0]}]
controllers: [{law: pid, kp: 1, kd: 1}]
)"),
              HasSubstr("field 'controllers[0].ki': missing"));
}

TEST(ExperimentSpec, ReferenceErrors) {
  // Non-increasing times, a size mismatch, and a duration before the last set-point.
  const std::string e = errorOf(R"(id: T
robot: sv1
reference:
  - {time: 0, target: [0.2, 0, 0]}
  - {time: 3, target: [0.1, 0, 0]}
  - {time: 2, target: [0.1, 0]}
duration: 2.5
controllers: [{law: pd, kp: 1, kd: 1}]
)");
  EXPECT_THAT(
      e, HasSubstr("bad.yaml:6:12: field 'reference[2].time': value '2': expected a time > 3 s"));
  EXPECT_THAT(e, HasSubstr("field 'reference[2].target'"));
  EXPECT_THAT(e, HasSubstr("field 'duration': value '2.5': expected a duration > 3 s"));
}

TEST(ExperimentSpec, SweepErrors) {
  EXPECT_THAT(errorOf(std::string(kMinimal) + "sweep: {kind: kp, levels: [-0.2, -1.5]}\n"),
              HasSubstr("field 'sweep.levels[1]': value '-1.5': expected a relative change"));
  EXPECT_THAT(errorOf(std::string(kMinimal) + "sweep: {kind: ki, levels: [0.1]}\n"),
              HasSubstr("controllers with an integral for a ki sweep"));
  EXPECT_THAT(errorOf(std::string(kMinimal) + "sweep: {kind: p, p: [1, 0]}\n"),
              HasSubstr("field 'sweep.p[1]': value '0': expected an integer in [1, 1000]"));
  EXPECT_THAT(errorOf(std::string(kMinimal) + "sweep: {kind: goal, goals: [[0.1, 0]]}\n"),
              HasSubstr("field 'sweep.goals[0]'"));
}

TEST(ExperimentSpec, MissingFieldsAndSyntaxErrors) {
  const std::string e = errorOf("id: T\n");
  EXPECT_THAT(e, HasSubstr("field 'robot': missing"));
  EXPECT_THAT(e, HasSubstr("field 'reference': missing"));
  EXPECT_THAT(e, HasSubstr("field 'controllers': missing"));
  EXPECT_THAT(errorOf("id: [T\n"), HasSubstr("YAML syntax error"));
  EXPECT_THAT(errorOf(std::string(kMinimal) + "control_path: motors\n"),
              HasSubstr("field 'control_path': value 'motors': expected one of torque, stack"));
  EXPECT_THAT(errorOf(std::string(kMinimal) + "mismatch: {stiffness_scale: 0}\n"),
              HasSubstr("field 'mismatch.stiffness_scale': value '0'"));
  auto missing = parseExperimentFile("/nonexistent/x.yaml");
  ASSERT_FALSE(missing);
  EXPECT_THAT(
      missing.error().message,
      HasSubstr("/nonexistent/x.yaml: cannot read the experiment file: No such file or directory"));
}

}  // namespace
}  // namespace softshape::experiment
