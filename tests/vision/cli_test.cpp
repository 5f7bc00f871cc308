// `softshape render` and `softshape track` end to end: the outputs read back with OpenCV, the
// tracker on a video the CLI rendered, the comparison with the log, and bad input → exit 2 with
// a message naming the file, the field or flag, the value and what was expected.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <ostream>
#include <string>
#include <sys/wait.h>

#include "softshape/vision/calibration.hpp"
#include "softshape/vision/render.hpp"
#include "softshape/vision/tracker.hpp"

#include "vision_fixtures.hpp"

namespace softshape::vision {
namespace {

struct CliRun {
  int code{-1};
  std::string output;  ///< stdout and stderr
};

CliRun cli(const std::string& args) {
  const std::string command = std::string(SOFTSHAPE_CLI_PATH) + " " + args + " 2>&1";
  CliRun r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

using testing::countFrames;

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static int suites = 0;  // one folder per suite (Cli, CliBadInput)
    folder_ = testing::tempFolder("cli" + std::to_string(suites++));
    log_ = testing::writeSimulatedLog(folder_);
  }
  static std::string folder_;
  static std::string log_;
};
std::string Cli::folder_;
std::string Cli::log_;

TEST_F(Cli, RenderMp4HasTheFrameCountAndSize) {
  const std::string out = folder_ + "/shape.mp4";
  const CliRun r = cli("render " + log_ + " --out " + out + " --fps 10 --size 320x180 --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("21 frames of 320x180 px"), std::string::npos) << r.output;
  EXPECT_EQ(countFrames(out, cv::Size(320, 180)), 21);  // 0 … 2 s at 10 Hz
}

TEST_F(Cli, RenderGifWithFfmpeg) {
  if (findFfmpeg().empty()) GTEST_SKIP() << "ffmpeg is not on PATH (Debian package ffmpeg)";
  const std::string out = folder_ + "/shape.gif";
  const CliRun r = cli("render " + log_ + " --out " + out +
                       " --fps 5 --size 200x120 --start 0.5 --end 1.5 --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(countFrames(out, cv::Size(200, 120)), 6);
}

TEST_F(Cli, RenderFramesFolderAndItsOverwritePolicy) {
  const std::string out = folder_ + "/frames";
  CliRun r = cli("render " + log_ + " --out " + out + "/ --fps 4 --size 240x160 --no-panel");
  ASSERT_EQ(r.code, 0) << r.output;
  int pngs = 0;
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(e.path().extension(), ".png");
    EXPECT_EQ(cv::imread(e.path().string()).size(), cv::Size(240, 160));
    ++pngs;
  }
  EXPECT_EQ(pngs, 9);
  r = cli("render " + log_ + " --out " + out + "/ --fps 4");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("not empty; give --force"), std::string::npos) << r.output;
}

TEST_F(Cli, TrackARenderedVideoAndCompareWithItsLog) {
  // The CLI renders the run from 0.4 s on, seen face on; the tracker follows the marker and the
  // comparison finds the 0.4 s offset.
  const std::string video = folder_ + "/track_video.avi";
  CliRun r = cli("render " + log_ + " --out " + video +
                 " --fps 20 --size 320x240 --no-panel --azimuth -90 --elevation 0 --start 0.4 "
                 "--force");
  ASSERT_EQ(r.code, 0) << r.output;
  RenderOptions options;
  const std::string marker = folder_ + "/tip.png";
  ASSERT_TRUE(cv::imwrite(marker, renderMarker(19, options, cv::Scalar::all(245))));
  const std::string csv = folder_ + "/tip.csv";
  r = cli("track " + video + " --template " + marker + " --out " + csv + " --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("33 frames, 33 tracked, 0 lost"), std::string::npos) << r.output;
  auto rows = readTrackCsv(csv);
  ASSERT_TRUE(rows) << rows.error().message;
  EXPECT_EQ(rows->size(), 33U);
  r = cli("track " + csv + " --compare " + log_ + " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto json = nlohmann::json::parse(r.output);
  EXPECT_NEAR(json["offset_s"].template get<double>(), 0.4, 0.01) << r.output;
  EXPECT_LT(json["error"]["max_norm_px"].template get<double>(), 1.5) << r.output;
  r = cli("track " + csv + " --compare " + log_);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("time offset +0.40"), std::string::npos) << r.output;
}

TEST_F(Cli, CropTemplateFromAFrameTracksTheSameMarker) {
  const std::string frames = folder_ + "/crop_frames";
  CliRun r = cli("render " + log_ + " --out " + frames +
                 "/ --fps 5 --size 320x240 --no-panel --azimuth -90 --elevation 0");
  ASSERT_EQ(r.code, 0) << r.output;
  // Where the marker is in frame 0, from the tracker with the rendered template.
  RenderOptions options;
  const std::string rendered = folder_ + "/rendered_tip.png";
  ASSERT_TRUE(cv::imwrite(rendered, renderMarker(19, options, cv::Scalar::all(245))));
  r = cli("track " + frames + " --template " + rendered + " --out " + folder_ + "/a.csv --force");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto a = readTrackCsv(folder_ + "/a.csv");
  ASSERT_TRUE(a);
  const TrackRow first = a->front();
  const std::string cropped = folder_ + "/cropped_tip.png";
  r = cli("track " + frames + " --crop-template " + std::to_string(std::lround(first.u)) + "," +
          std::to_string(std::lround(first.v)) + " --out " + cropped + " --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(cv::imread(cropped).size(), cv::Size(21, 21));
  r = cli("track " + frames + " --template " + cropped + " --out " + folder_ + "/b.csv --force");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto b = readTrackCsv(folder_ + "/b.csv");
  ASSERT_TRUE(b);
  ASSERT_EQ(a->size(), b->size());
  // The same motion up to the crop's rounding (a constant shift below a pixel).
  const double du = (*b)[0].u - (*a)[0].u;
  const double dv = (*b)[0].v - (*a)[0].v;
  EXPECT_LT(std::hypot(du, dv), 1.0);
  for (std::size_t k = 0; k < a->size(); ++k) {
    EXPECT_EQ((*b)[k].status, TrackStatus::kTracked) << k;
    EXPECT_NEAR((*b)[k].u - du, (*a)[k].u, 0.3) << k;
    EXPECT_NEAR((*b)[k].v - dv, (*a)[k].v, 0.3) << k;
  }
}

TEST_F(Cli, CalibrateWritesAScaleTheTrackerReads) {
  const std::string calib = folder_ + "/scale.yaml";
  CliRun r =
      cli("track --calibrate --points 10,20,110,20 --distance 0.05 --out " + calib + " --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("scale 0.0005 m/px"), std::string::npos) << r.output;
  auto c = readCalibration(calib);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_DOUBLE_EQ(c->m_per_px, 0.0005);
}

TEST_F(Cli, CalibrateACameraFromBoardsAndRenderThroughIt) {
  const Checkerboard board{7, 6, 0.02};
  const std::vector<std::pair<double, double>> views = {{0.3, -1.0},
                                                        {1.6, -0.9},
                                                        {2.8, -0.95},
                                                        {-1.9, -0.85},
                                                        {-0.6, -1.2},
                                                        {0.9, -1.35},
                                                        {-2.9, -0.9},
                                                        {2.2, -0.85}};
  std::string images;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::string name = folder_ + "/board" + std::to_string(i) + ".png";
    ASSERT_TRUE(cv::imwrite(
        name,
        testing::renderBoard(testing::knownCamera(views[i].first, views[i].second, 0.42, board),
                             board)));
    images += " " + name;
  }
  const std::string calib = folder_ + "/camera.yaml";
  CliRun r = cli("track --calibrate --checkerboard" + images +
                 " --board 7x6 --square 0.02 --pose-image 1 --out " + calib + " --force");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("camera from 8 images"), std::string::npos) << r.output;
  auto c = readCalibration(calib);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_NEAR(c->camera.intrinsics.fx_px, 400.0, 4.0);
  const Camera truth = testing::knownCamera(views[1].first, views[1].second, 0.42, board);
  EXPECT_LT((c->camera.center() - truth.center()).norm(), 0.004);
  // The camera file is a camera for `render`: frames of its image size.
  const std::string frames = folder_ + "/camera_frames";
  r = cli("render " + log_ + " --camera " + calib + " --out " + frames + "/ --fps 2 --no-panel");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(cv::imread(frames + "/frame_00000.png").size(), cv::Size(320, 240));
  // A scale calibration is not a camera.
  const std::string scale = folder_ + "/scale_only.yaml";
  r = cli("track --calibrate --scale 0.001 --out " + scale + " --force");
  ASSERT_EQ(r.code, 0) << r.output;
  r = cli("render " + log_ + " --camera " + scale + " --out " + folder_ + "/x.mp4 --force");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("kind scale: expected a camera calibration"), std::string::npos)
      << r.output;
}

struct BadInput {
  std::string name;
  std::string args;  ///< {F} = the test folder, {LOG} = the log
  std::string message;
  friend void PrintTo(const BadInput& b, std::ostream* os) { *os << b.name; }
};

class CliBadInput : public Cli, public ::testing::WithParamInterface<BadInput> {};

std::string expand(std::string text, const std::string& folder, const std::string& log) {
  for (const auto& [key, value] :
       {std::pair<std::string, std::string>{"{F}", folder}, {"{LOG}", log}})
    for (auto at = text.find(key); at != std::string::npos; at = text.find(key))
      text.replace(at, key.size(), value);
  return text;
}

TEST_P(CliBadInput, ExitsTwoNamingTheProblem) {
  // Inputs the cases refer to: a frames folder, a template, a text file posing as an image, a
  // calibration with a bad field.
  static const bool prepared = [] {
    const std::string frames = folder_ + "/bad_frames";
    std::filesystem::create_directories(frames);
    cv::imwrite(frames + "/frame_00000.png", cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(200)));
    RenderOptions options;
    cv::imwrite(folder_ + "/marker.png", renderMarker(19, options, cv::Scalar::all(245)));
    std::ofstream(folder_ + "/not_an_image.png") << "hello\n";
    std::ofstream(folder_ + "/bad_calib.yaml") << "kind: scale\nm_per_px: 2 mm\n";
    return true;
  }();
  ASSERT_TRUE(prepared);
  const CliRun r = cli(expand(GetParam().args, folder_, log_));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(expand(GetParam().message, folder_, log_)), std::string::npos)
      << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Cases,
    CliBadInput,
    ::testing::Values(
        BadInput{"MissingVideo",
                 "track {F}/no_such.mp4 --template {F}/marker.png --out {F}/x.csv --force",
                 "{F}/no_such.mp4: no such video file or frames folder"},
        BadInput{"BadTemplate",
                 "track {F}/bad_frames --template {F}/not_an_image.png --out {F}/x.csv --force",
                 "option --template: {F}/not_an_image.png: not a readable image"},
        BadInput{"RoiOutOfFrame",
                 "track {F}/bad_frames --template {F}/marker.png --roi 100,50,100,50 --out "
                 "{F}/x.csv --force",
                 "option --roi: ROI 100,50,100,50: outside the 160x120 px frame"},
        BadInput{"RoiNotPixels",
                 "track {F}/bad_frames --template {F}/marker.png --roi 1,2,3 --out {F}/x.csv",
                 "option --roi"},
        BadInput{"BadCalibField",
                 "track {F}/bad_frames --template {F}/marker.png --calib {F}/bad_calib.yaml --out "
                 "{F}/x.csv --force",
                 "{F}/bad_calib.yaml:2:11: field 'm_per_px': value 2 mm: expected a dimensionless "
                 "number > 0"},
        BadInput{"RenderMissingLog",
                 "render {F}/no_such_log.csv --out {F}/y.mp4",
                 "{F}/no_such_log.csv"},
        BadInput{"RenderBadExtension",
                 "render {LOG} --out {F}/y.webm",
                 "option --out: {F}/y.webm: extension '.webm'"},
        BadInput{"RenderBadSize",
                 "render {LOG} --out {F}/y.mp4 --size 20x10",
                 "option --size: value '20x10': expected WxH in pixels"},
        BadInput{"RenderStartOutsideLog",
                 "render {LOG} --out {F}/y.mp4 --start 5",
                 "option --start: value 5 s: expected a time in the log's"},
        BadInput{"CropOutsideFrame",
                 "track {F}/bad_frames --crop-template 2,2 --out {F}/t.png",
                 "option --crop-template: a 21 px square around (2, 2) px: outside the 160x120 px "
                 "frame"},
        BadInput{"CompareBadCsv",
                 "track {F}/bad_calib.yaml --compare {LOG}",
                 "{F}/bad_calib.yaml:1: header"}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace softshape::vision
