// The viewer page writer: the embedded geometry is the model's kinematics of the log's states
// (backbone, tendons, platforms, reference ghost), frames at the display rate, the page holds
// three.js and a scene that cannot end its script element, its size is bounded, and bad input
// gets an error naming what is wrong.
#include "softshape/viewer/viewer.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

#include "builtin_model.hpp"
#include "temp_dir.hpp"

namespace softshape::viewer {
namespace {

namespace fs = std::filesystem;

/// A fresh, empty folder for one test, removed afterwards.
class TempDir : public softshape::testing::TempDir {
 public:
  TempDir() : softshape::testing::TempDir("viewer") {}
};

Model sv2() {
  return softshape::testing::builtinModel("sv2");
}

/// The state of the synthetic run at time t: every coordinate moving (bends up to 0.5 rad).
VectorX stateAt(const Model& model, double t) {
  VectorX q(model.nq);
  for (int k = 0; k < model.nq; ++k)
    q[k] = model.isAngle(k) ? 0.5 * std::sin(0.7 * t + k) : 0.004 * std::sin(1.3 * t);
  return q;
}

/// A log of `model` at 100 Hz for `duration` s: q = stateAt(t), the reference stepping at 1 s.
runlog::LogFile syntheticLog(const Model& model, double duration, const std::string& path) {
  auto table = runlog::makeTable(model, 0);
  EXPECT_TRUE(table.hasValue());
  auto layout = runlog::standardLayout(model);
  const int rows = static_cast<int>(std::lround(duration * 100.0)) + 1;
  table->reserve(rows);
  for (int i = 0; i < rows; ++i) {
    auto row = table->appendRow();
    const double t = i / 100.0;
    row[static_cast<std::size_t>(layout->t)] = t;
    const VectorX q = stateAt(model, t);
    for (int k = 0; k < model.nq; ++k) {
      row[static_cast<std::size_t>(layout->q[static_cast<std::size_t>(k)])] = q[k];
      row[static_cast<std::size_t>(layout->ref[static_cast<std::size_t>(k)])] =
          t < 1.0 ? 0.1 * (k + 1) : (model.isAngle(k) ? -0.2 : 0.0);
    }
  }
  runlog::LogFile log;
  log.table = std::move(*table);
  log.metadata = {{"robot", "sv2"}, {"controller", "PD"}, {"status", "ok"}};
  log.path = path;
  return log;
}

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The scene JSON embedded in a page.
nlohmann::json sceneOf(const std::string& page) {
  const std::string open = "<script id=\"scene\" type=\"application/json\">";
  const auto a = page.find(open);
  EXPECT_NE(a, std::string::npos);
  const auto b = page.find("</script>", a);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

Vector3 pointAt(const nlohmann::json& ints, std::size_t k) {
  return {ints[3 * k].get<double>() * kPositionScale,
          ints[3 * k + 1].get<double>() * kPositionScale,
          ints[3 * k + 2].get<double>() * kPositionScale};
}

TEST(Viewer, BackboneOfEveryFrameIsTheModelsKinematicsOfTheLoggedStateToTheMicrometre) {
  const Model model = sv2();
  const runlog::LogFile log = syntheticLog(model, 3.0, "synthetic.csv");
  PageOptions options;
  options.display_rate_hz = 10.0;
  options.points_per_segment = 6;
  auto c = caseJson(model, log, options);
  ASSERT_TRUE(c.hasValue()) << c.error().message;
  ASSERT_EQ((*c)["t"].size(), 31u);  // 0, 0.1, ..., 3.0 s
  Data data(model);
  for (std::size_t f = 0; f < (*c)["t"].size(); ++f) {
    const double t = (*c)["t"][f].get<double>();
    EXPECT_NEAR(t, 0.1 * static_cast<double>(f), 1e-9);
    const VectorX q = stateAt(model, t);
    forwardKinematics(model, data, q);
    const Matrix3X expected = sampleBackbone(model, data, q, options.points_per_segment);
    const auto& backbone = (*c)["backbone"][f];
    ASSERT_EQ(backbone.size(), static_cast<std::size_t>(3 * expected.cols()));
    for (Index k = 0; k < expected.cols(); ++k)
      EXPECT_LE((pointAt(backbone, static_cast<std::size_t>(k)) - expected.col(k)).norm(), 1e-6)
          << "frame " << f << " point " << k;
    // Platforms: the tip frame's axis of every segment.
    for (int i = 0; i < model.num_segments; ++i) {
      const Vector3 z = framePose(model, data, q, i, 1.0).linear().col(2);
      const auto& n = (*c)["normals"][f];
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(n[static_cast<std::size_t>(3 * i + a)].get<double>() * 1e-6, z[a], 1e-6);
    }
    // q series: the logged state, rounded to 1e-6.
    for (int k = 0; k < model.nq; ++k)
      EXPECT_NEAR((*c)["q"][static_cast<std::size_t>(k)][f].get<double>(), q[k], 1e-6);
  }
}

TEST(Viewer, TendonsRunAtTheirOffsetInEveryCrossSectionUpToTheirSegmentsTip) {
  const Model model = sv2();
  ASSERT_GT(model.numTendons(), 0);
  const runlog::LogFile log = syntheticLog(model, 1.0, "synthetic.csv");
  PageOptions options;
  options.display_rate_hz = 5.0;
  auto c = caseJson(model, log, options);
  ASSERT_TRUE(c.hasValue()) << c.error().message;
  Data data(model);
  const std::size_t f = 3;
  const VectorX q = stateAt(model, (*c)["t"][f].get<double>());
  forwardKinematics(model, data, q);
  const auto& tendons = (*c)["tendons"][f];
  ASSERT_EQ(tendons.size(), static_cast<std::size_t>(model.numTendons()));
  const int n = options.points_per_segment;
  for (int j = 0; j < model.numTendons(); ++j) {
    const TendonModel& tendon = model.tendons[static_cast<std::size_t>(j)];
    const auto& line = tendons[static_cast<std::size_t>(j)];
    EXPECT_EQ(line.size(), static_cast<std::size_t>(3 * ((tendon.segment + 1) * n + 1)));
    const Vector3 offset(tendon.offset.x(), tendon.offset.y(), 0.0);
    const Vector3 end = framePose(model, data, q, tendon.segment, 1.0) * offset;
    EXPECT_LE((pointAt(line, line.size() / 3 - 1) - end).norm(), 1e-6) << tendon.name;
    // Every point is |offset| from the backbone point of the same σ.
    for (std::size_t k = 0; k < line.size() / 3; ++k)
      EXPECT_NEAR(
          (pointAt(line, k) - pointAt((*c)["backbone"][f], k)).norm(), tendon.offset.norm(), 2e-6);
  }
}

TEST(Viewer, DistinctReferencesAreDrawnOnceAndIndexedPerFrame) {
  const Model model = sv2();
  const runlog::LogFile log = syntheticLog(model, 2.0, "synthetic.csv");
  PageOptions options;
  options.display_rate_hz = 4.0;
  auto c = caseJson(model, log, options);
  ASSERT_TRUE(c.hasValue()) << c.error().message;
  ASSERT_EQ((*c)["ref_shapes"].size(), 2u);  // the step at 1 s
  Data data(model);
  for (std::size_t f = 0; f < (*c)["t"].size(); ++f) {
    const double t = (*c)["t"][f].get<double>();
    EXPECT_EQ((*c)["ref_index"][f].get<int>(), t < 1.0 ? 0 : 1) << t;
  }
  VectorX ref(model.nq);
  for (int k = 0; k < model.nq; ++k) ref[k] = model.isAngle(k) ? -0.2 : 0.0;
  forwardKinematics(model, data, ref);
  const Matrix3X expected = sampleBackbone(model, data, ref, options.points_per_segment);
  const auto& shape = (*c)["ref_shapes"][1];
  for (Index k = 0; k < expected.cols(); ++k)
    EXPECT_LE((pointAt(shape, static_cast<std::size_t>(k)) - expected.col(k)).norm(), 1e-6);
}

TEST(Viewer, ADivergedRunIsDrawnUpToItsLastFiniteState) {
  const Model model = sv2();
  runlog::LogFile log = syntheticLog(model, 2.0, "diverged.csv");
  const int q0 = log.table.column("q_S1_dx");
  for (int r = 150; r < log.table.rows; ++r)
    log.table.row(r)[static_cast<std::size_t>(q0)] = std::numeric_limits<double>::quiet_NaN();
  PageOptions options;
  options.display_rate_hz = 7.0;  // 1.49 s is not a multiple of 1/7 s: the last row is added
  auto c = caseJson(model, log, options);
  ASSERT_TRUE(c.hasValue()) << c.error().message;
  EXPECT_EQ((*c)["rows_drawn"].get<int>(), 150);
  EXPECT_NEAR((*c)["log_end_s"].get<double>(), 1.49, 1e-9);
  EXPECT_NEAR((*c)["t"].back().get<double>(), 1.49, 1e-9);
  for (const auto& frame : (*c)["backbone"])
    for (const auto& v : frame) EXPECT_TRUE(v.is_number_integer());
}

TEST(Viewer, RunPageInlinesThreeJsAndAnEscapedSceneWithinASizeBound) {
  if (Status s = checkAvailable(); !s) GTEST_SKIP() << s.message();
  const TempDir dir;
  const Model model = sv2();
  runlog::LogFile log = syntheticLog(model, 4.0, dir.file("run.csv"));
  log.metadata["controller"] = "PD </script><b>";
  ASSERT_TRUE(runlog::writeLog(log.path, log.table, log.metadata));
  PageOptions options;  // 30 Hz, 8 points per segment
  auto info = writeRunPage(log.path, dir.file("run.html"), options);
  ASSERT_TRUE(info.hasValue()) << info.error().message;
  const std::string page = readAll(dir.file("run.html"));
  EXPECT_EQ(info->bytes, page.size());
  EXPECT_EQ(info->cases, 1);
  EXPECT_EQ(info->frames, 121);
  EXPECT_NE(page.find("REVISION"), std::string::npos);  // three.js itself
  EXPECT_NE(page.find("OrbitControls"), std::string::npos);
  EXPECT_EQ(page.find("/*@"), std::string::npos);           // every marker replaced
  EXPECT_EQ(page.find("</script><b>"), std::string::npos);  // the name cannot end the script
  const nlohmann::json scene = sceneOf(page);
  EXPECT_EQ(scene["format"], std::string(kSceneFormat));
  EXPECT_EQ(scene["cases"][0]["name"], "PD </script><b>");
  EXPECT_EQ(scene["robot"]["segments"].size(), 2u);
  // The frames after the first are differences from the previous one; summed up they are the
  // geometry caseJson() computes.
  EXPECT_EQ(scene["frames_encoding"], "delta");
  auto whole = caseJson(model, log, options);
  ASSERT_TRUE(whole.hasValue()) << whole.error().message;
  for (const char* key : {"backbone", "tendons", "normals"}) {
    nlohmann::json frames = scene["cases"][0][key];
    const auto add = [](nlohmann::json& cur, const nlohmann::json& prev, auto& self) -> void {
      for (std::size_t i = 0; i < cur.size(); ++i) {
        if (cur[i].is_array()) {
          self(cur[i], prev[i], self);
        } else {
          cur[i] = cur[i].get<std::int64_t>() + prev[i].get<std::int64_t>();
        }
      }
    };
    for (std::size_t f = 1; f < frames.size(); ++f) add(frames[f], frames[f - 1], add);
    EXPECT_EQ(frames, (*whole)[key]) << key;
  }
  // The size: three.js and the template, plus at most 1 kB per frame of SV2 at 8 points (this
  // run moves all the time; a converging run's frames are smaller).
  const auto library = fs::file_size(threeJsPath()) + fs::file_size(orbitControlsPath());
  EXPECT_LT(page.size(), library + 40'000 + 1'000 * 121) << page.size();
  EXPECT_GT(page.size(), library);
}

TEST(Viewer, ExperimentPageListsEveryCaseWithItsStatusInOrder) {
  if (Status s = checkAvailable(); !s) GTEST_SKIP() << s.message();
  const TempDir dir;
  const Model model = sv2();
  fs::create_directories(dir.path() / "logs");
  runlog::LogFile ok = syntheticLog(model, 1.0, (dir.path() / "logs" / "000_pd.csv").string());
  ASSERT_TRUE(runlog::writeLog(ok.path, ok.table, ok.metadata));
  runlog::LogFile bad = syntheticLog(model, 1.0, (dir.path() / "logs" / "001_pid.csv").string());
  for (int r = 50; r < bad.table.rows; ++r) bad.table.row(r)[1] = std::nan("");
  ASSERT_TRUE(runlog::writeLog(bad.path, bad.table, bad.metadata));
  const nlohmann::json summary = {
      {"experiment", "TEST"},
      {"robot", "sv2"},
      {"title", "three cases"},
      {"cases",
       {{{"controller", "PD"}, {"variation", ""}, {"status", "ok"}, {"log", "logs/000_pd.csv"}},
        {{"controller", "PID"},
         {"variation", "+10%"},
         {"status", "diverged"},
         {"message", "left the divergence bounds"},
         {"log", "logs/001_pid.csv"}},
        {{"controller", "PD+"}, {"status", "setup error"}, {"log", nullptr}}}}};
  ASSERT_TRUE(runlog::writeTextFile(dir.file("summary.json"), summary.dump()));
  auto info = writeExperimentPage(dir.path().string(), dir.file("viewer.html"));
  ASSERT_TRUE(info.hasValue()) << info.error().message;
  EXPECT_EQ(info->cases, 3);
  const nlohmann::json scene = sceneOf(readAll(dir.file("viewer.html")));
  ASSERT_EQ(scene["cases"].size(), 3u);
  EXPECT_EQ(scene["cases"][0]["name"], "PD");
  EXPECT_EQ(scene["cases"][1]["name"], "PID +10%");
  EXPECT_EQ(scene["cases"][1]["status"], "diverged");
  EXPECT_EQ(scene["cases"][1]["message"], "left the divergence bounds");
  EXPECT_NEAR(scene["cases"][1]["log_end_s"].get<double>(), 0.49, 1e-9);
  EXPECT_EQ(scene["cases"][2]["status"], "setup error");
  EXPECT_FALSE(scene["cases"][2].contains("t"));  // listed, not drawn
  // The default view holds every drawn point.
  for (int a = 0; a < 3; ++a) {
    const double lo = scene["bounds"]["min"][static_cast<std::size_t>(a)].get<double>();
    const double hi = scene["bounds"]["max"][static_cast<std::size_t>(a)].get<double>();
    const double c = scene["view"]["center"][static_cast<std::size_t>(a)].get<double>();
    EXPECT_LE(hi - lo, scene["view"]["span"].get<double>());
    EXPECT_NEAR(c, 0.5 * (lo + hi), 1e-4);
  }
}

TEST(Viewer, BadInputGetsAnErrorNamingWhatIsWrong) {
  const Model model = sv2();
  const runlog::LogFile log = syntheticLog(model, 1.0, "x.csv");
  PageOptions options;
  options.display_rate_hz = 0.0;
  auto c = caseJson(model, log, options);
  ASSERT_FALSE(c.hasValue());
  EXPECT_NE(c.error().message.find("display rate: value 0 Hz: expected 1..200 Hz"),
            std::string::npos)
      << c.error().message;
  options = {};
  options.points_per_segment = 1;
  c = caseJson(model, log, options);
  ASSERT_FALSE(c.hasValue());
  EXPECT_NE(c.error().message.find("points per segment: value 1"), std::string::npos);

  // The page writers (they need three.js).
  if (Status s = checkAvailable(); !s) GTEST_SKIP() << s.message();
  const TempDir dir;
  auto missing = writeRunPage(dir.file("none.csv"), dir.file("none.html"));
  ASSERT_FALSE(missing.hasValue());
  EXPECT_NE(missing.error().message.find(dir.file("none.csv")), std::string::npos);

  // A log whose sidecar names no robot.
  runlog::LogFile anonymous = syntheticLog(model, 1.0, dir.file("anon.csv"));
  ASSERT_TRUE(runlog::writeLog(anonymous.path, anonymous.table, nlohmann::json::object()));
  auto no_robot = writeRunPage(anonymous.path, dir.file("anon.html"));
  ASSERT_FALSE(no_robot.hasValue());
  EXPECT_NE(no_robot.error().message.find("which robot?"), std::string::npos);
  EXPECT_NE(no_robot.error().message.find("anon.csv.json"), std::string::npos);

  // A folder without summary.json.
  auto no_summary = writeExperimentPage(dir.path().string(), dir.file("v.html"));
  ASSERT_FALSE(no_summary.hasValue());
  EXPECT_NE(no_summary.error().message.find("summary.json"), std::string::npos);

  // A template without its markers.
  fs::create_directories(dir.path() / "web");
  for (const char* name : {"viewer.html", "viewer.js", "viewer.css"})
    ASSERT_TRUE(runlog::writeTextFile((dir.path() / "web" / name).string(), "<html></html>"));
  auto page = renderPage(nlohmann::json::object(), (dir.path() / "web").string());
  ASSERT_FALSE(page.hasValue());
  EXPECT_NE(page.error().message.find("viewer.html: expected the marker"), std::string::npos)
      << page.error().message;
}

TEST(Viewer, TheWebFolderIsFoundAndSoftshapeWebDirOverridesIt) {
  auto found = findWebDir();
  ASSERT_TRUE(found.hasValue()) << found.error().message;
  EXPECT_TRUE(fs::exists(fs::path(*found) / "viewer.js"));
  const TempDir dir;
  ::setenv("SOFTSHAPE_WEB_DIR", dir.path().c_str(), 1);
  auto empty = findWebDir();
  ::unsetenv("SOFTSHAPE_WEB_DIR");
  ASSERT_FALSE(empty.hasValue());
  EXPECT_NE(empty.error().message.find("SOFTSHAPE_WEB_DIR=" + dir.path().string()),
            std::string::npos);
}

}  // namespace
}  // namespace softshape::viewer
