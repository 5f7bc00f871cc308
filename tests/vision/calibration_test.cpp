// Calibration: a known scale and a known camera (intrinsics and pose) recovered from rendered
// checkerboards; calib.yaml written and read back; bad fields named with file, line, column,
// field, value and expectation.
#include "softshape/vision/calibration.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <ostream>

#include "vision_fixtures.hpp"

namespace softshape::vision {
namespace {

using testing::knownCamera;
using testing::renderBoard;

TEST(Calibration, ScaleFromAFrontoParallelBoard) {
  const Checkerboard board{7, 6, 0.01};
  // Straight onto the board from 0.5 m below it (the board's z points away from the camera):
  // 0.5 m / 400 px = 1.25 mm/px in the board's plane.
  const Camera camera = knownCamera(0.0, -std::numbers::pi / 2, 0.5, board);
  const cv::Mat image = renderBoard(camera, board);
  auto c = scaleFromCheckerboard(image, board, "board.png");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->kind, CalibrationKind::kScale);
  EXPECT_NEAR(c->m_per_px, 0.5 / 400.0, 0.003 * 0.5 / 400.0);
  const auto origin = camera.project(Vector3::Zero());
  EXPECT_NEAR((c->origin_px - *origin).norm(), 0.0, 0.2);
}

TEST(Calibration, ScaleFromTwoPointsAndTheirDistance) {
  auto c = scaleFromPoints({10.0, 20.0}, {110.0, 20.0}, 0.05);
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->m_per_px, 0.0005);
  const auto p = pixelToWorld(*c, {60.0, 10.0});
  ASSERT_TRUE(p);
  EXPECT_NEAR((*p - Vector3(0.025, 0.0, 0.005)).norm(), 0.0, 1e-15);  // z up: v above the origin
  EXPECT_FALSE(scaleFromPoints({1, 1}, {1.5, 1}, 0.01));
  EXPECT_FALSE(scaleFromPoints({1, 1}, {50, 1}, -0.01));
}

TEST(Calibration, CameraIntrinsicsAndPoseFromRenderedBoards) {
  const Checkerboard board{7, 6, 0.02};
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  const std::vector<std::pair<double, double>> views = {{0.3, -1.0},
                                                        {1.6, -0.9},
                                                        {2.8, -0.95},
                                                        {-1.9, -0.85},
                                                        {-0.6, -1.2},
                                                        {0.9, -1.35},
                                                        {-2.9, -0.9},
                                                        {2.2, -0.85},
                                                        {-1.2, -0.9},
                                                        {0.0, -1.5}};
  for (std::size_t i = 0; i < views.size(); ++i) {
    images.push_back(renderBoard(knownCamera(views[i].first, views[i].second, 0.42, board), board));
    names.push_back("board" + std::to_string(i) + ".png");
  }
  auto c = calibrateCheckerboard(images, names, board, 2);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->kind, CalibrationKind::kCamera);
  EXPECT_LT(c->rms_reprojection_px, 0.3);
  const Intrinsics& in = c->camera.intrinsics;
  EXPECT_NEAR(in.fx_px, 400.0, 4.0);
  EXPECT_NEAR(in.fy_px, 400.0, 4.0);
  EXPECT_NEAR(in.cx_px, 161.0, 3.0);
  EXPECT_NEAR(in.cy_px, 118.0, 3.0);
  const Camera truth = knownCamera(views[2].first, views[2].second, 0.42, board);
  const double angle = Eigen::AngleAxisd(c->camera.R_cw * truth.R_cw.transpose()).angle();
  EXPECT_LT(angle, 0.5 * std::numbers::pi / 180.0) << "rotation off by " << angle << " rad";
  EXPECT_LT((c->camera.center() - truth.center()).norm(), 0.003)
      << c->camera.center().transpose() << " vs " << truth.center().transpose();
  // A pixel back onto the board plane lands where the board point is.
  const Vector3 corner(0.06, 0.04, 0.0);
  const auto px = truth.project(corner);
  const auto back = pixelToWorld(*c, *px);
  ASSERT_TRUE(back);
  EXPECT_LT((*back - corner).norm(), 0.001);
}

TEST(Calibration, MissingBoardIsNamed) {
  const cv::Mat blank(240, 320, CV_8UC3, cv::Scalar::all(128));
  auto r = findBoard(blank, Checkerboard{7, 6, 0.02}, "empty.png");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("empty.png: no checkerboard of 7x6 inner corners found"),
            std::string::npos);
}

TEST(CalibrationYaml, RoundTripsBothKinds) {
  Calibration scale;
  scale.kind = CalibrationKind::kScale;
  scale.m_per_px = 3.25e-4;
  scale.origin_px = {101.5, 88.25};
  auto back = parseCalibration(calibrationYaml(scale), "scale.yaml");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->m_per_px, scale.m_per_px);
  EXPECT_EQ(back->origin_px, scale.origin_px);

  Calibration cam;
  cam.kind = CalibrationKind::kCamera;
  cam.camera = orbitCamera(320, 240, 0.7, 0.4, 0.5, Vector3(0, 0, 0.05), 0.8);
  cam.camera.intrinsics.distortion = {-0.1, 0.02, 0.0, 0.0, 0.001};
  cam.plane_point = {0.0, 0.01, 0.0};
  cam.plane_normal = {0.0, 1.0, 0.0};
  const std::string path = testing::tempFolder("yaml") + "/calib.yaml";
  ASSERT_TRUE(writeCalibration(path, cam));
  auto read = readCalibration(path);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(read->kind, CalibrationKind::kCamera);
  EXPECT_EQ(read->camera.R_cw, cam.camera.R_cw);
  EXPECT_EQ(read->camera.t_cw, cam.camera.t_cw);
  EXPECT_EQ(read->camera.intrinsics.fx_px, cam.camera.intrinsics.fx_px);
  EXPECT_EQ(read->camera.intrinsics.distortion, cam.camera.intrinsics.distortion);
  EXPECT_EQ(read->plane_point, cam.plane_point);
}

struct BadField {
  std::string yaml;
  std::string expected;
  friend void PrintTo(const BadField& b, std::ostream* os) { *os << b.expected; }
};

class CalibrationYamlErrors : public ::testing::TestWithParam<BadField> {};

TEST_P(CalibrationYamlErrors, NameFileLineFieldValueAndExpectation) {
  auto r = parseCalibration(GetParam().yaml, "calib.yaml");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(GetParam().expected), std::string::npos) << r.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Fields,
    CalibrationYamlErrors,
    ::testing::Values(
        BadField{
            "kind: scale\nm_per_px: -1\n",
            "calib.yaml:2:11: field 'm_per_px': value -1: expected a dimensionless number > 0"},
        BadField{"kind: scale\n", "field 'm_per_px'"},
        BadField{"kind: lens\n",
                 "calib.yaml:1:7: field 'kind': value lens: expected scale or camera"},
        BadField{"kind: scale\nm_per_px: 0.001\nscael: 2\n", "unknown key 'scael'"},
        BadField{
            "kind: camera\nimage_size_px: [320, 240]\nfocal_px: [400, 400]\ncenter_px: [160, "
            "120]\nrotation: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]\ntranslation: [0 m, 0 m, 1 m]\n",
            "calib.yaml:5:11: field 'rotation': value [[1, 0, 0], [0, 1, 0], [0, 0, 2]]: "
            "expected a rotation matrix"},
        BadField{"kind: camera\nimage_size_px: [320, 240]\nfocal_px: [400, 400]\ncenter_px: [160, "
                 "120]\nrotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ntranslation: [0, 0, 1]\n",
                 "field 'translation[0]': value 0: expected a length"},
        BadField{"kind: camera\nimage_size_px: [320.5, 240]\nfocal_px: [400, 400]\ncenter_px: "
                 "[160, 120]\nrotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ntranslation: [0 m, 0 "
                 "m, 1 m]\n",
                 "field 'image_size_px'"}));

}  // namespace
}  // namespace softshape::vision
