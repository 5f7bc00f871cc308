// The renderer: backbone pixels where the model's backbone projects (computed here from the PCC
// closed form of docs/conventions.md, not from the library's kinematics), the tip marker centred
// on the projected tip, and the video outputs read back.
#include "softshape/vision/render.hpp"

#include <cmath>
#include <filesystem>
#include <gtest/gtest.h>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <ostream>

#include "softshape/model/robot_file.hpp"

#include "builtin_model.hpp"
#include "vision_fixtures.hpp"

namespace softshape::vision {
namespace {

/// Backbone point of a single PCC segment at σ (base at the origin, identity base frame):
/// t(σ) = L·(A Δx, A Δy, B), A = (1 − cos σΔ)/Δ², B = sin(σΔ)/Δ (docs/conventions.md).
Vector3 pccPoint(double dx, double dy, double length, double sigma) {
  const double d = std::hypot(dx, dy);
  if (d < 1e-9) return Vector3(0.0, 0.0, sigma * length);
  const double a = (1.0 - std::cos(sigma * d)) / (d * d);
  const double b = std::sin(sigma * d) / d;
  return length * Vector3(a * dx, a * dy, b);
}

Model sv1() {
  return softshape::testing::builtinModel("sv1");
}

double distanceToPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d a = line[i];
    const Eigen::Vector2d ab = line[i + 1] - a;
    const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - (a + s * ab)).norm());
  }
  return best;
}

bool near(const cv::Vec3b& pixel, const cv::Scalar& color, int tolerance) {
  for (int c = 0; c < 3; ++c)
    if (std::abs(pixel[c] - static_cast<int>(color[c])) > tolerance) return false;
  return true;
}

struct Case {
  double dx, dy, dl, azimuth, elevation;
  friend void PrintTo(const Case& c, std::ostream* os) {
    *os << "q = (" << c.dx << ", " << c.dy << ", " << c.dl << "), azimuth " << c.azimuth
        << " rad, elevation " << c.elevation << " rad";
  }
};

class RenderBackbone : public ::testing::TestWithParam<Case> {};

TEST_P(RenderBackbone, PixelsLieOnTheProjectedModelBackboneAndTheMarkerOnTheTip) {
  const Case k = GetParam();
  const Model model = sv1();
  const double length = model.segments[0].rest_length + k.dl;
  const Vector3 q(k.dx, k.dy, k.dl);
  const Scene scene = makeScene(model, {0.0, 1.0}, MatrixX(q.transpose().replicate(2, 1)));
  const Camera camera = framingCamera(model, 320, 240, k.azimuth, k.elevation);
  RenderOptions options;
  options.ghost = false;
  options.tendons = false;
  options.platforms = false;
  options.ground = false;
  options.marker_radius_px = 5.0;
  options.backbone_thickness_px = 2;
  const cv::Mat frame = renderFrame(scene, camera, 0.5, options);
  ASSERT_EQ(frame.cols, 320);
  ASSERT_EQ(frame.rows, 240);

  // The model backbone, projected with the pinhole formula written out here.
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i <= 200; ++i) {
    const Vector3 pc = camera.R_cw * pccPoint(k.dx, k.dy, length, i / 200.0) + camera.t_cw;
    line.emplace_back(camera.intrinsics.fx_px * pc.x() / pc.z() + camera.intrinsics.cx_px,
                      camera.intrinsics.fy_px * pc.y() / pc.z() + camera.intrinsics.cy_px);
  }
  const Eigen::Vector2d tip = line.back();
  int backbone_pixels = 0;
  double worst = 0.0;
  double marker_u = 0.0;
  double marker_v = 0.0;
  int marker_pixels = 0;
  for (int v = 0; v < frame.rows; ++v)
    for (int u = 0; u < frame.cols; ++u) {
      const auto& px = frame.at<cv::Vec3b>(v, u);
      const Eigen::Vector2d p(u, v);
      if (near(px, options.backbone_color, 40) && (p - tip).norm() > options.marker_radius_px + 2) {
        ++backbone_pixels;
        worst = std::max(worst, distanceToPolyline(p, line));
      }
      if (near(px, options.marker_outer, 30)) {
        marker_u += u;
        marker_v += v;
        ++marker_pixels;
      }
    }
  EXPECT_GT(backbone_pixels, 50);
  EXPECT_LE(worst, 2.0) << "a backbone-coloured pixel " << worst << " px from the projection";
  // Every projected point away from the marker has a backbone pixel within 1.5 px.
  for (std::size_t i = 0; i < line.size(); i += 10) {
    if ((line[i] - tip).norm() < options.marker_radius_px + 3) continue;
    bool found = false;
    for (int dv = -2; dv <= 2 && !found; ++dv)
      for (int du = -2; du <= 2 && !found; ++du) {
        const int u = static_cast<int>(std::lround(line[i].x())) + du;
        const int v = static_cast<int>(std::lround(line[i].y())) + dv;
        if (u < 0 || v < 0 || u >= frame.cols || v >= frame.rows) continue;
        found = near(frame.at<cv::Vec3b>(v, u), options.backbone_color, 40) &&
                (Eigen::Vector2d(u, v) - line[i]).norm() <= 1.5;
      }
    EXPECT_TRUE(found) << "no backbone pixel near projected point " << i << " ("
                       << line[i].transpose() << ")";
  }
  ASSERT_GT(marker_pixels, 20);
  EXPECT_NEAR(marker_u / marker_pixels, tip.x(), 0.3);
  EXPECT_NEAR(marker_v / marker_pixels, tip.y(), 0.3);
}

INSTANTIATE_TEST_SUITE_P(Shapes,
                         RenderBackbone,
                         ::testing::Values(Case{0.0, 0.0, 0.0, -std::numbers::pi / 2, 0.0},
                                           Case{0.5, 0.0, -0.005, -std::numbers::pi / 2, 0.2},
                                           Case{0.3, -0.4, -0.01, -1.0, 0.35},
                                           Case{-0.7, 0.2, 0.002, 2.5, -0.2}));

TEST(Render, PanelWidensTheFrameAndTheGhostFollowsTheReference) {
  const Scene& scene = testing::simulatedScene();
  const Camera camera = framingCamera(scene.model, 240, 200, -1.0, 0.3);
  RenderOptions options;
  options.panel_width_px = 160;
  const cv::Mat frame = renderFrame(scene, camera, 1.0, options);
  EXPECT_EQ(frame.cols, 400);
  EXPECT_EQ(frame.rows, 200);
  // The ghost at q̄(1 s) = (0.4, 0, 0): its tip pixel is ghost-coloured (it extends past the
  // backbone's tip because q has not quite reached q̄).
  RenderOptions ghost_only = options;
  ghost_only.panel_width_px = 0;
  ghost_only.tendons = false;
  ghost_only.platforms = false;
  ghost_only.ground = false;
  const VectorX ref = scene.referenceAt(1.0);
  EXPECT_NEAR(ref[0], 0.4, 1e-12);
  const cv::Mat view = renderFrame(scene, camera, 1.0, ghost_only);
  const Matrix3X ghost = backbonePoints(scene.model, ref, 32);
  const auto mid = camera.project(ghost.col(ghost.cols() / 2));
  ASSERT_TRUE(mid);
  const cv::Vec3b px = view.at<cv::Vec3b>(static_cast<int>(std::lround(mid->y())),
                                          static_cast<int>(std::lround(mid->x())));
  EXPECT_TRUE(near(px, ghost_only.ghost_color, 40) || near(px, ghost_only.backbone_color, 60))
      << px;
}

TEST(Render, StateIsInterpolatedBetweenRowsAndHeldBeyondTheEnds) {
  const Model model = sv1();
  MatrixX q(2, 3);
  q << 0.0, 0.0, 0.0, 0.2, -0.1, 0.004;
  const Scene scene = makeScene(model, {1.0, 2.0}, q);
  EXPECT_NEAR(scene.stateAt(1.25)[0], 0.05, 1e-12);
  EXPECT_NEAR(scene.stateAt(1.25)[1], -0.025, 1e-12);
  EXPECT_NEAR(scene.stateAt(0.0)[0], 0.0, 1e-12);
  EXPECT_NEAR(scene.stateAt(5.0)[2], 0.004, 1e-12);
}

class VideoOutput : public ::testing::Test {
 protected:
  void writeFrames(const std::string& path, int n) {
    const Scene& scene = testing::simulatedScene();
    const Camera camera = framingCamera(scene.model, 192, 160, -1.0, 0.3);
    RenderOptions options;
    options.panel_width_px = 128;
    auto sink = VideoSink::open(path, 20.0, cv::Size(320, 160));
    ASSERT_TRUE(sink) << sink.error().message;
    for (int k = 0; k < n; ++k) {
      const Status st = sink->write(renderFrame(scene, camera, 0.1 * k, options));
      ASSERT_TRUE(st) << st.message();
    }
    const Status st = sink->finish();
    ASSERT_TRUE(st) << st.message();
  }
};

TEST_F(VideoOutput, Mp4ReadsBackWithItsFrameCountAndSize) {
  const std::string path = testing::tempFolder("mp4") + "/shape.mp4";
  writeFrames(path, 12);
  EXPECT_EQ(testing::countFrames(path, cv::Size(320, 160)), 12);
  // Nothing but the video is left in the folder (the temporary was renamed).
  int files = 0;
  for ([[maybe_unused]] const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(VideoOutput, GifThroughFfmpeg) {
  if (findFfmpeg().empty()) GTEST_SKIP() << "ffmpeg is not on PATH (Debian package ffmpeg)";
  const std::string path = testing::tempFolder("gif") + "/shape.gif";
  writeFrames(path, 6);
  EXPECT_EQ(testing::countFrames(path, cv::Size(320, 160)), 6);
}

TEST_F(VideoOutput, FolderOfPngFrames) {
  const std::string folder = testing::tempFolder("frames") + "/frames/";
  writeFrames(folder, 4);
  for (int k = 0; k < 4; ++k) {
    const cv::Mat frame = cv::imread(folder + "frame_0000" + std::to_string(k) + ".png");
    ASSERT_FALSE(frame.empty()) << k;
    EXPECT_EQ(frame.size(), cv::Size(320, 160));
  }
  EXPECT_FALSE(std::filesystem::exists(folder + "frame_00004.png"));
}

TEST(VideoFormat, FromTheOutputPath) {
  EXPECT_EQ(*videoFormatOf("a/shape.MP4"), VideoFormat::kMp4);
  EXPECT_EQ(*videoFormatOf("shape.avi"), VideoFormat::kAvi);
  EXPECT_EQ(*videoFormatOf("shape.gif"), VideoFormat::kGif);
  EXPECT_EQ(*videoFormatOf("frames/"), VideoFormat::kFrames);
  const auto bad = videoFormatOf("shape.webm");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("extension '.webm': expected .mp4, .avi, .gif or a folder"),
            std::string::npos)
      << bad.error().message;
}

}  // namespace
}  // namespace softshape::vision
