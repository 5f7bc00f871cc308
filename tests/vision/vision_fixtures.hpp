#pragma once
// Shared inputs of the vision tests: a short closed-loop run of SV1 (the experiment runner's
// digital twin, written as a run log and read back as a Scene), a textured background and a
// temporary folder.

#include <filesystem>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/vision/calibration.hpp"
#include "softshape/vision/camera.hpp"
#include "softshape/vision/render.hpp"

namespace softshape::vision::testing {

/// A fresh folder `name` in this test process's folder under the test temporary directory; the
/// process's folder is removed when the process exits.
inline std::string tempFolder(const std::string& name) {
  struct Owned {
    std::filesystem::path root = std::filesystem::path(::testing::TempDir()) /
                                 ("softshape_vision_" + std::to_string(::getpid()));
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;
    Owned() = default;
    ~Owned() {
      std::error_code ec;
      std::filesystem::remove_all(root, ec);
    }
  };
  static const Owned owned;
  const std::filesystem::path p = owned.root / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// SV1 under PID: Δx steps 0 → 0.4 rad at 0.2 s, → 0.15 rad at 1.2 s (a bending in the world
/// x–z plane); 2 s at 100 Hz. The log is written to `folder`/run.csv (with its sidecar); returns
/// its path.
inline std::string writeSimulatedLog(const std::string& folder) {
  const std::string spec_text = R"(id: VISION
robot: sv1
targets: actuated
reference:
  - {time: 0.0, target: [0.0, 0.0, 0.0]}
  - {time: 0.2, target: [0.4, 0.0, 0.0]}
  - {time: 1.2, target: [0.15, 0.0, 0.0]}
duration: 2.0
control_rate: 100.0
seed: 1
controllers:
  - {label: "PID", law: pid, kp: 16, kd: 2, ki: 11}
)";
  auto spec = experiment::parseExperimentYaml(spec_text, "vision_fixtures");
  EXPECT_TRUE(spec) << (spec ? "" : spec.error().message);
  auto description = loadRobot("sv1");
  EXPECT_TRUE(description) << (description ? "" : description.error().message);
  auto model = buildModel(*description);
  const auto cases = experiment::expandCases(*spec);
  const experiment::CaseResult r = experiment::runCase(*model, *spec, cases.front());
  EXPECT_TRUE(r.ok()) << r.message;
  const std::string path = folder + "/run.csv";
  const Status st = runlog::writeLog(path, r.log, experiment::caseMetadata(*model, *spec, r.spec));
  EXPECT_TRUE(st) << st.message();
  return path;
}

/// The simulated run as a Scene (loadScene on the log).
inline const Scene& simulatedScene() {
  static const Scene scene = [] {
    const std::string folder = tempFolder("scene");
    auto s = loadScene(writeSimulatedLog(folder));
    EXPECT_TRUE(s) << (s ? "" : s.error().message);
    return *s;
  }();
  return scene;
}

/// A smooth random texture (blobs of 4–30 px) in 60..200 gray, BGR; deterministic.
inline cv::Mat texture(cv::Size size, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat coarse(size.height / 8 + 2, size.width / 8 + 2, CV_8UC3);
  rng.fill(coarse, cv::RNG::UNIFORM, cv::Scalar::all(60), cv::Scalar::all(200));
  cv::Mat fine(size, CV_8UC3);
  rng.fill(fine, cv::RNG::UNIFORM, cv::Scalar::all(-25), cv::Scalar::all(25));
  cv::Mat out;
  cv::resize(coarse, out, size, 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 1.5);
  out += fine;  // saturating
  return out;
}

/// The board seen by `camera` (from its z < 0 side): a white card one square wider than the pattern
/// on every side, dark squares where (a + b) is even for square (a, b), a = −1 … columns − 1
/// (docs/tracking.md).
inline cv::Mat renderBoard(const Camera& camera, const Checkerboard& board) {
  cv::Mat image(
      camera.intrinsics.height_px, camera.intrinsics.width_px, CV_8UC3, cv::Scalar::all(120));
  const double s = board.square_m;
  const auto quad = [&](double x0, double y0, double x1, double y1, const cv::Scalar& color) {
    std::vector<cv::Point> pts;
    for (const auto& [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}) {
      const auto p = camera.project(Vector3(x, y, 0.0));
      ASSERT_TRUE(p);
      pts.emplace_back(static_cast<int>(std::lround(p->x() * 16)),
                       static_cast<int>(std::lround(p->y() * 16)));
    }
    cv::fillConvexPoly(image, pts, color, cv::LINE_AA, 4);
  };
  quad(-2 * s, -2 * s, (board.columns + 1) * s, (board.rows + 1) * s, cv::Scalar::all(235));
  for (int a = -1; a < board.columns; ++a)
    for (int b = -1; b < board.rows; ++b)
      if ((a + b) % 2 == 0) quad(a * s, b * s, (a + 1) * s, (b + 1) * s, cv::Scalar::all(25));
  return image;
}

/// The frames of a video file read back through OpenCV, each checked to be `expected` in size.
inline int countFrames(const std::string& path, cv::Size expected) {
  cv::VideoCapture capture(path);
  EXPECT_TRUE(capture.isOpened()) << path;
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.size(), expected);
    ++frames;
  }
  return frames;
}

/// The test camera of the calibration tests: 320 × 240 px, f = 400 px, c = (161, 118) px, on an
/// orbit around the board's centre.
inline Camera knownCamera(double azimuth,
                          double elevation,
                          double distance,
                          const Checkerboard& board) {
  const Vector3 centre(
      0.5 * (board.columns - 1) * board.square_m, 0.5 * (board.rows - 1) * board.square_m, 0.0);
  Camera c = orbitCamera(320, 240, azimuth, elevation, distance, centre, 0.8);
  c.intrinsics.fx_px = 400.0;
  c.intrinsics.fy_px = 400.0;
  c.intrinsics.cx_px = 161.0;
  c.intrinsics.cy_px = 118.0;
  return c;
}

}  // namespace softshape::vision::testing
