// The tracker on a synthetic video the project renders itself: SV1's tip moving through a
// closed-loop run, seen on a textured background with noise, blur and a short occlusion. The
// comparison with the log recovers a known time offset with sub-pixel error.
#include "softshape/vision/tracker.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "softshape/vision/compare.hpp"

#include "vision_fixtures.hpp"

namespace softshape::vision {
namespace {

constexpr double kFps = 30.0;

struct Video {
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Vector2d> truth;  ///< projected model tip per frame [px]
  std::vector<bool> occluded;
  Camera camera;
  RenderOptions options;
};

/// Frames k = 0 … n−1 at video time k / fps showing log time k / fps + offset; frames in
/// [occlude_from, occlude_to) have the tip covered by a patch of background texture.
Video renderVideo(double offset, int n, int occlude_from, int occlude_to) {
  const Scene& scene = testing::simulatedScene();
  Video video;
  video.camera = framingCamera(scene.model, 320, 240, -std::numbers::pi / 2, 0.0);
  video.options.background_image = testing::texture(cv::Size(320, 240), 7);
  video.options.ghost = false;
  video.options.ground = false;
  const cv::Mat cover = testing::texture(cv::Size(320, 240), 99);
  cv::RNG rng(12345);
  for (int k = 0; k < n; ++k) {
    const double t = k / kFps + offset;
    cv::Mat frame = renderFrame(scene, video.camera, t, video.options);
    const Matrix3X backbone = backbonePoints(scene.model, scene.stateAt(t), 32);
    const Eigen::Vector2d tip = *video.camera.project(backbone.col(backbone.cols() - 1));
    const bool hidden = k >= occlude_from && k < occlude_to;
    if (hidden) {
      const cv::Rect patch(static_cast<int>(tip.x()) - 14, static_cast<int>(tip.y()) - 14, 29, 29);
      cover(patch).copyTo(frame(patch));
    }
    cv::GaussianBlur(frame, frame, cv::Size(0, 0), 0.8);
    cv::Mat noise(frame.size(), CV_16SC3);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 4.0);
    cv::Mat noisy;
    frame.convertTo(noisy, CV_16SC3);
    noisy += noise;
    noisy.convertTo(frame, CV_8UC3);
    video.frames.push_back(frame);
    video.truth.push_back(tip);
    video.occluded.push_back(hidden);
  }
  return video;
}

cv::Mat markerTemplate(const RenderOptions& options) {
  return renderMarker(
      2 * static_cast<int>(std::ceil(options.marker_radius_px)) + 5, options, cv::Scalar::all(128));
}

TEST(Tracker, FollowsTheTipWithinAPixelFlagsTheOcclusionAndReacquires) {
  const int occ_from = 24;
  const int occ_to = 30;
  const Video video = renderVideo(0.0, 60, occ_from, occ_to);
  auto tracker = TipTracker::create(markerTemplate(video.options), TrackerOptions{});
  ASSERT_TRUE(tracker) << tracker.error().message;
  double worst = 0.0;
  int tracked = 0;
  for (int k = 0; k < static_cast<int>(video.frames.size()); ++k) {
    const TrackSample s = tracker->update(video.frames[static_cast<std::size_t>(k)], k, k / kFps);
    EXPECT_EQ(s.frame, k);
    if (video.occluded[static_cast<std::size_t>(k)]) {
      EXPECT_EQ(s.status, TrackStatus::kLost) << "frame " << k << " confidence " << s.confidence;
      EXPECT_TRUE(std::isnan(s.u));
      continue;
    }
    const TrackStatus expected = k == occ_to ? TrackStatus::kReacquired : TrackStatus::kTracked;
    EXPECT_EQ(s.status, expected) << "frame " << k << " confidence " << s.confidence;
    const double err = std::hypot(s.u - video.truth[static_cast<std::size_t>(k)].x(),
                                  s.v - video.truth[static_cast<std::size_t>(k)].y());
    EXPECT_LT(err, 1.0) << "frame " << k;
    EXPECT_GT(s.confidence, 0.6);
    worst = std::max(worst, err);
    ++tracked;
  }
  EXPECT_EQ(tracked, 60 - (occ_to - occ_from));
  // The tip moves: the test would pass trivially for a still marker.
  EXPECT_GT((video.truth[10] - video.truth[40]).norm(), 10.0);
  RecordProperty("worst_error_px", std::to_string(worst));
}

TEST(Tracker, RoiRestrictsTheSearch) {
  const Video video = renderVideo(0.0, 3, 0, 0);
  TrackerOptions options;
  const Eigen::Vector2d tip = video.truth[0];
  // A region that does not hold the marker: the tip is lost in every frame.
  options.roi = cv::Rect(tip.x() > 160 ? 0 : 200, 0, 100, 100);
  auto tracker = TipTracker::create(markerTemplate(video.options), options);
  ASSERT_TRUE(tracker);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(tracker->update(video.frames[static_cast<std::size_t>(k)], k, 0.0).status,
              TrackStatus::kLost);
}

TEST(Tracker, BadTemplatesAreRefused) {
  EXPECT_FALSE(TipTracker::create(cv::Mat(), TrackerOptions{}));
  EXPECT_FALSE(TipTracker::create(cv::Mat(3, 3, CV_8UC3, cv::Scalar::all(0)), TrackerOptions{}));
  auto flat = TipTracker::create(cv::Mat(15, 15, CV_8UC3, cv::Scalar::all(90)), TrackerOptions{});
  ASSERT_FALSE(flat);
  EXPECT_NE(flat.error().message.find("flat"), std::string::npos);
}

TEST(Tracker, CsvRoundTripWithCalibratedPositions) {
  std::vector<TrackSample> samples = {
      {0, 0.0, 100.0, 50.0, 0.93, TrackStatus::kTracked},
      {1, 1.0 / 30, std::nan(""), std::nan(""), 0.2, TrackStatus::kLost},
      {2, 2.0 / 30, 101.25, 49.5, 0.9, TrackStatus::kReacquired}};
  auto calib = scaleFromPoints({0.0, 0.0}, {100.0, 0.0}, 0.05);
  ASSERT_TRUE(calib);
  const std::string path = testing::tempFolder("csv") + "/tip.csv";
  ASSERT_TRUE(runlog::writeTextFile(path, trackCsv(samples, &*calib)));
  auto rows = readTrackCsv(path);
  ASSERT_TRUE(rows) << rows.error().message;
  ASSERT_EQ(rows->size(), 3U);
  EXPECT_EQ((*rows)[0].status, TrackStatus::kTracked);
  EXPECT_NEAR((*rows)[0].xyz.x(), 0.05, 1e-12);
  EXPECT_NEAR((*rows)[0].xyz.z(), -0.025, 1e-12);
  EXPECT_TRUE(std::isnan((*rows)[1].u));
  EXPECT_FALSE((*rows)[1].xyz.allFinite());
  EXPECT_EQ((*rows)[2].status, TrackStatus::kReacquired);
  EXPECT_NEAR((*rows)[2].u, 101.25, 1e-9);
}

std::vector<TrackRow> trackRows(const Video& video, const Calibration* calib) {
  auto tracker = TipTracker::create(markerTemplate(video.options), TrackerOptions{});
  EXPECT_TRUE(tracker);
  std::vector<TrackRow> rows;
  for (int k = 0; k < static_cast<int>(video.frames.size()); ++k) {
    const TrackSample s = tracker->update(video.frames[static_cast<std::size_t>(k)], k, k / kFps);
    TrackRow r;
    r.time = s.time;
    r.frame = s.frame;
    r.u = s.u;
    r.v = s.v;
    r.confidence = s.confidence;
    r.status = s.status;
    if (calib != nullptr && s.status != TrackStatus::kLost)
      r.xyz = *pixelToWorld(*calib, Eigen::Vector2d(s.u, s.v));
    rows.push_back(r);
  }
  return rows;
}

TEST(Compare, RecoversAKnownTimeOffsetWithSubPixelError) {
  // The video starts 0.3 s into the log.
  const double offset = 0.3;
  const Video video = renderVideo(offset, 45, 30, 34);
  const Scene& scene = testing::simulatedScene();
  auto r = compareTrack(trackRows(video, nullptr), scene, CompareOptions{});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->calibrated);
  EXPECT_NEAR(r->offset_s, offset, 0.005);
  EXPECT_LE(r->offset_range_s.x(), r->offset_s);
  EXPECT_GE(r->offset_range_s.y(), r->offset_s);
  EXPECT_LT(r->offset_range_s.y() - r->offset_range_s.x(), 0.05);
  EXPECT_EQ(r->frames_used, 45 - 4);
  EXPECT_LT(r->mean_px, 0.5);
  EXPECT_LT(r->max_px, 1.0);
  // The fitted scale is the camera's at the robot's plane: f / depth [px/m].
  const double depth = (video.camera.R_cw * Vector3::Zero() + video.camera.t_cw).z();
  EXPECT_NEAR(r->scale, video.camera.intrinsics.fx_px / depth, 0.02 * r->scale);
  EXPECT_LT(r->error.max_norm, 1.0 / r->scale);
  RecordProperty("offset_s", std::to_string(r->offset_s));
  RecordProperty("mean_px", std::to_string(r->mean_px));
}

TEST(Compare, CalibratedTrackGivesMetresAndTheOffset) {
  const double offset = 0.25;
  const Video video = renderVideo(offset, 45, 0, 0);
  const Scene& scene = testing::simulatedScene();
  // A scale calibration in the robot's bending plane y = 0, seen face on.
  const double depth = (video.camera.R_cw * Vector3::Zero() + video.camera.t_cw).z();
  Calibration calib;
  calib.kind = CalibrationKind::kScale;
  calib.m_per_px = depth / video.camera.intrinsics.fx_px;
  calib.origin_px = *video.camera.project(Vector3::Zero());
  CompareOptions options;
  options.m_per_px = metresPerPixel(calib);
  auto r = compareTrack(trackRows(video, &calib), scene, options);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->calibrated);
  EXPECT_NEAR(r->offset_s, offset, 0.005);
  EXPECT_LT(r->error.max_norm, calib.m_per_px);
  EXPECT_LT(r->max_px, 1.0);
}

TEST(Compare, RefusesTooFewFrames) {
  const Scene& scene = testing::simulatedScene();
  std::vector<TrackRow> rows(5);
  auto r = compareTrack(rows, scene, CompareOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("expected at least 10"), std::string::npos);
}

}  // namespace
}  // namespace softshape::vision
