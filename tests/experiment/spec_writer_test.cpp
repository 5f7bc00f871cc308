// Experiment spec writer: what it writes parses back (parseExperimentYaml, parseExperimentFile) to
// the same spec, numbers bit for bit; what it cannot express is refused.
#include "softshape/experiment/spec_writer.hpp"

#include <filesystem>
#include <fstream>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

namespace softshape::experiment {
namespace {

using ::testing::HasSubstr;

ExperimentSpec tunedLikeSpec() {
  ExperimentSpec s;
  s.id = "SI";
  s.title = "single set-point: gains tuned \"by hand\" # not a comment";
  s.robot = "sv1";
  s.reference.push_back({0.0, (VectorX(3) << 0.2, 0.0, -0.001).finished(), {}});
  s.reference.push_back({1.5, (VectorX(3) << 0.1 + 0.2, 1.0 / 3.0, 0.0).finished(), {}});
  s.duration = 4.25;
  s.control_rate = 250.0;
  s.control_path = ControlPath::kStack;
  s.motor_speed_limit = false;
  s.seed = 18446744073709551615ULL;  // the largest seed survives (no double on the way)
  s.snapshot_times = {0.0, 0.5};
  s.noise.angle_std = 1e-3;
  s.mismatch.mass_scale = 1.1;
  ControllerSpec pd;
  pd.label = "PD";
  pd.law = "pd";
  pd.kp = VectorX::Constant(1, 8.606);
  pd.kd = VectorX::Constant(1, 0.002617);
  ControllerSpec sp;
  sp.label = "P-SatI-D s_p";
  sp.law = "psatid-poly";
  sp.kp = (VectorX(3) << 1.0 / 7.0, 2.5, 200.0).finished();  // per coordinate
  sp.kd = VectorX::Constant(1, 1e-5);
  sp.ki = VectorX::Constant(1, 0.1199);
  sp.p = 3;
  sp.deadband = (VectorX(3) << 1e-3, 1e-3, 5e-5).finished();  // per coordinate [rad, rad, m]
  sp.reset_integral = true;
  sp.gravity_compensation = false;
  s.controllers = {pd, sp};
  return s;
}

void expectSameVector(const VectorX& a, const VectorX& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (Index i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

void expectSameSpec(const ExperimentSpec& a, const ExperimentSpec& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.title, b.title);
  EXPECT_EQ(a.robot, b.robot);
  EXPECT_EQ(a.target_coordinates, b.target_coordinates);
  ASSERT_EQ(a.reference.size(), b.reference.size());
  for (std::size_t i = 0; i < a.reference.size(); ++i) {
    EXPECT_EQ(a.reference[i].time, b.reference[i].time);
    expectSameVector(a.reference[i].target, b.reference[i].target, "target");
  }
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.control_rate, b.control_rate);
  EXPECT_EQ(a.integrator, b.integrator);
  EXPECT_EQ(a.rtol, b.rtol);
  EXPECT_EQ(a.control_path, b.control_path);
  EXPECT_EQ(a.motor_speed_limit, b.motor_speed_limit);
  EXPECT_EQ(a.ideal_actuator, b.ideal_actuator);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.divergence_angle, b.divergence_angle);
  EXPECT_EQ(a.snapshot_times, b.snapshot_times);
  EXPECT_EQ(a.noise.angle_std, b.noise.angle_std);
  EXPECT_EQ(a.noise.length_std, b.noise.length_std);
  EXPECT_EQ(a.mismatch.mass_scale, b.mismatch.mass_scale);
  EXPECT_EQ(a.mismatch.stiffness_scale, b.mismatch.stiffness_scale);
  ASSERT_EQ(a.controllers.size(), b.controllers.size());
  for (std::size_t i = 0; i < a.controllers.size(); ++i) {
    const ControllerSpec& x = a.controllers[i];
    const ControllerSpec& y = b.controllers[i];
    EXPECT_EQ(x.label, y.label);
    EXPECT_EQ(x.law, y.law);
    expectSameVector(x.kp, y.kp, x.label + " kp");
    expectSameVector(x.kd, y.kd, x.label + " kd");
    expectSameVector(x.ki, y.ki, x.label + " ki");
    EXPECT_EQ(x.p, y.p);
    // No deadband is "none" however it is held (an empty vector or zeros).
    const auto deadband = [](const VectorX& d) {
      return d.size() == 0 || d.cwiseAbs().maxCoeff() == 0.0 ? VectorX(VectorX::Zero(1)) : d;
    };
    expectSameVector(deadband(x.deadband), deadband(y.deadband), x.label + " deadband");
    EXPECT_EQ(x.reset_integral, y.reset_integral);
    EXPECT_EQ(x.gravity_compensation, y.gravity_compensation);
  }
}

TEST(ExperimentSpecWriter, RoundTripsThroughTheParser) {
  const ExperimentSpec spec = tunedLikeSpec();
  auto text = experimentYaml(spec, "made by a test\n\nsecond line");
  ASSERT_TRUE(text) << text.error().message;
  EXPECT_EQ(text->rfind("# made by a test\n#\n# second line\n", 0), 0U) << *text;
  auto back = parseExperimentYaml(*text, "written.yaml");
  ASSERT_TRUE(back) << back.error().message << "\n" << *text;
  expectSameSpec(spec, *back);
  // Written again, the text is the same (a fixed point).
  auto again = experimentYaml(*back, "made by a test\n\nsecond line");
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, *text);
  // A gain that is a scalar is written as one (broadcast), not as a list of one.
  EXPECT_THAT(*text, HasSubstr("kp: 8.606"));
  EXPECT_THAT(*text, HasSubstr("ki: 0.1199"));
}

TEST(ExperimentSpecWriter, BuiltinSpecsRoundTrip) {
  for (int variant : {1, 2}) {
    auto spec = builtinExperiment("SI", variant);
    ASSERT_TRUE(spec) << spec.error().message;
    auto text = experimentYaml(*spec);
    ASSERT_TRUE(text) << text.error().message;
    auto back = parseExperimentYaml(*text, "si.yaml");
    ASSERT_TRUE(back) << back.error().message << "\n" << *text;
    expectSameSpec(*spec, *back);
  }
}

TEST(ExperimentSpecWriter, TheFileLoaderReadsAWrittenFile) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("softshape_spec_writer_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "tuned.yaml";
  const ExperimentSpec spec = tunedLikeSpec();
  auto text = experimentYaml(spec);
  ASSERT_TRUE(text) << text.error().message;
  {
    std::ofstream out(path);
    out << *text;
  }
  auto back = parseExperimentFile(path.string());
  ASSERT_TRUE(back) << back.error().message;
  expectSameSpec(spec, *back);
  std::filesystem::remove_all(dir);
}

TEST(ExperimentSpecWriter, RefusesWhatItCannotWrite) {
  ExperimentSpec spec = tunedLikeSpec();
  spec.sweep.kind = SweepKind::kProportional;
  spec.sweep.levels = {-0.1, 0.1};
  spec.metrics.band_fraction = 0.05;
  spec.controllers[0].kd[0] = std::numeric_limits<double>::infinity();
  auto text = experimentYaml(spec);
  ASSERT_FALSE(text);
  EXPECT_THAT(text.error().message, HasSubstr("field 'sweep': kind kp"));
  EXPECT_THAT(text.error().message, HasSubstr("field 'metrics'"));
  EXPECT_THAT(text.error().message, HasSubstr("field 'controllers[0].kd': value inf: not finite"));
  ExperimentSpec empty = tunedLikeSpec();
  empty.controllers.clear();
  auto none = experimentYaml(empty);
  ASSERT_FALSE(none);
  EXPECT_THAT(none.error().message, HasSubstr("field 'controllers': empty"));
}

}  // namespace
}  // namespace softshape::experiment
