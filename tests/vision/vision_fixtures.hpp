#pragma once
// Shared inputs of the vision tests: a short closed-loop run of SV1 (the experiment runner's
// digital twin, written as a run log and read back as a Scene), a textured background and a
// temporary folder.

#include <filesystem>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <string>
#include <unistd.h>

#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/log.hpp"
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

}  // namespace softshape::vision::testing
