// The renderer of runs (softshape/vision/render.hpp).
#include "softshape/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::vision {

namespace {

constexpr int kShift = 4;  // fixed-point bits of OpenCV's drawing (1/16 px)
constexpr double kShiftScale = 1 << kShift;

/// Linear interpolation of the rows of `values` at `time` (held beyond the ends).
VectorX interpolate(const std::vector<double>& times, const MatrixX& values, double time) {
  const auto n = static_cast<Index>(times.size());
  if (n == 0) return VectorX::Zero(values.cols());
  if (time <= times.front()) return values.row(0).transpose();
  if (time >= times.back()) return values.row(n - 1).transpose();
  const auto it = std::upper_bound(times.begin(), times.end(), time);
  const auto i1 = static_cast<Index>(it - times.begin());
  const Index i0 = i1 - 1;
  const double span = times[static_cast<std::size_t>(i1)] - times[static_cast<std::size_t>(i0)];
  const double w = span > 0.0 ? (time - times[static_cast<std::size_t>(i0)]) / span : 0.0;
  return ((1.0 - w) * values.row(i0) + w * values.row(i1)).transpose();
}

cv::Point fixedPoint(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x() * kShiftScale)),
          static_cast<int>(std::lround(p.y() * kShiftScale))};
}

/// Draws the projected polyline of `points` (3 × n world points), split where a point is behind
/// the camera.
void drawPolyline(cv::Mat& image,
                  const Camera& camera,
                  const Matrix3X& points,
                  const cv::Scalar& color,
                  int thickness) {
  std::vector<cv::Point> run;
  const auto flush = [&]() {
    if (run.size() >= 2)
      cv::polylines(image,
                    std::vector<std::vector<cv::Point>>{run},
                    false,
                    color,
                    thickness,
                    cv::LINE_AA,
                    kShift);
    run.clear();
  };
  for (Index i = 0; i < points.cols(); ++i) {
    const auto p = camera.project(points.col(i));
    if (!p) {
      flush();
      continue;
    }
    run.push_back(fixedPoint(*p));
  }
  flush();
}

/// A disc of radius r [m] in the x–y plane of `frame`, filled with alpha 0.35 and outlined.
void drawDisc(cv::Mat& image,
              const Camera& camera,
              const Isometry3& frame,
              double radius,
              const cv::Scalar& color) {
  constexpr int kPoints = 48;
  std::vector<cv::Point> poly;
  for (int k = 0; k < kPoints; ++k) {
    const double a = 2.0 * std::numbers::pi * k / kPoints;
    const auto p = camera.project(frame * Vector3(radius * std::cos(a), radius * std::sin(a), 0.0));
    if (!p) return;
    poly.push_back(fixedPoint(*p));
  }
  cv::Mat overlay = image.clone();
  cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{poly}, color, cv::LINE_AA, kShift);
  cv::addWeighted(overlay, 0.35, image, 0.65, 0.0, image);
  cv::polylines(
      image, std::vector<std::vector<cv::Point>>{poly}, true, color, 1, cv::LINE_AA, kShift);
}

double restHeight(const Model& model) {
  double h = 0.0;
  for (const auto& s : model.segments) h += s.rest_length;
  return h;
}

void drawGround(cv::Mat& image, const Camera& camera, const Model& model) {
  const double half = std::max(0.1, std::ceil(restHeight(model) / 0.05) * 0.05);
  const cv::Scalar color(215, 215, 215);
  for (double a = -half; a <= half + 1e-9; a += 0.05) {
    Matrix3X line(3, 2);
    line.col(0) = model.base * Vector3(a, -half, 0.0);
    line.col(1) = model.base * Vector3(a, half, 0.0);
    drawPolyline(image, camera, line, color, 1);
    line.col(0) = model.base * Vector3(-half, a, 0.0);
    line.col(1) = model.base * Vector3(half, a, 0.0);
    drawPolyline(image, camera, line, color, 1);
  }
}

void drawTendons(cv::Mat& image,
                 const Camera& camera,
                 const Model& model,
                 const Data& data,
                 const VectorX& q,
                 const RenderOptions& options) {
  // Each tendon runs through every segment up to its own at its cross-section offset.
  constexpr int kSamples = 16;
  for (const TendonModel& tendon : model.tendons) {
    Matrix3X points(3, (tendon.segment + 1) * kSamples + 1);
    Index col = 0;
    const Vector3 offset(tendon.offset.x(), tendon.offset.y(), 0.0);
    for (int s = 0; s <= tendon.segment; ++s)
      for (int k = (s == 0 ? 0 : 1); k <= kSamples; ++k)
        points.col(col++) =
            framePose(model, data, q, s, static_cast<double>(k) / kSamples) * offset;
    drawPolyline(image, camera, points.leftCols(col), options.tendon_color, 1);
  }
}

void drawPanel(cv::Mat& panel, const Scene& scene, double time, const RenderOptions& options) {
  panel.setTo(cv::Scalar(255, 255, 255));
  const Model& model = scene.model;
  const int nq = model.nq;
  if (nq == 0 || scene.times.empty()) return;
  double t0 = options.t_start;
  double t1 = options.t_end;
  if (!(t1 > t0)) {
    t0 = scene.times.front();
    t1 = scene.times.back();
  }
  if (!(t1 > t0)) t1 = t0 + 1.0;
  const int top = 16;
  const int left = 8;
  const int right = 8;
  const int row_h = std::max(12, (panel.rows - top) / nq);
  const double font = 0.35;
  cv::putText(panel,
              fmt::format("t = {:.2f} s", time),
              cv::Point(left, 12),
              cv::FONT_HERSHEY_SIMPLEX,
              font,
              cv::Scalar(0, 0, 0),
              1,
              cv::LINE_AA);
  const bool have_ref = scene.ref.rows() == scene.q.rows() && scene.ref.cols() == nq;
  const double w = panel.cols - left - right;
  const auto x_of = [&](double t) { return left + (t - t0) / (t1 - t0) * w; };
  for (int k = 0; k < nq; ++k) {
    const int y0 = top + k * row_h;
    const int h = row_h - 14;
    if (h < 4) break;
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t i = 0; i < scene.times.size(); ++i) {
      if (scene.times[i] < t0 || scene.times[i] > t1) continue;
      lo = std::min(lo, scene.q(static_cast<Index>(i), k));
      hi = std::max(hi, scene.q(static_cast<Index>(i), k));
      if (have_ref) {
        lo = std::min(lo, scene.ref(static_cast<Index>(i), k));
        hi = std::max(hi, scene.ref(static_cast<Index>(i), k));
      }
    }
    if (!std::isfinite(lo) || !std::isfinite(hi)) continue;
    const double pad = std::max(1e-6, 0.1 * (hi - lo));
    lo -= pad;
    hi += pad;
    const auto y_of = [&](double value) { return y0 + 12 + (hi - value) / (hi - lo) * h; };
    cv::rectangle(panel,
                  cv::Point(left, y0 + 12),
                  cv::Point(panel.cols - right, y0 + 12 + h),
                  cv::Scalar(225, 225, 225),
                  1);
    const VectorX now = scene.stateAt(time);
    cv::putText(
        panel,
        fmt::format(
            "{} = {:+.4f} {}", model.coordinateName(k), now[k], model.isAngle(k) ? "rad" : "m"),
        cv::Point(left, y0 + 10),
        cv::FONT_HERSHEY_SIMPLEX,
        font,
        cv::Scalar(60, 60, 60),
        1,
        cv::LINE_AA);
    const auto series = [&](const MatrixX& values, const cv::Scalar& color) {
      std::vector<cv::Point> pts;
      for (std::size_t i = 0; i < scene.times.size(); ++i) {
        if (scene.times[i] < t0 || scene.times[i] > t1) continue;
        pts.push_back(fixedPoint(
            Eigen::Vector2d(x_of(scene.times[i]), y_of(values(static_cast<Index>(i), k)))));
      }
      if (pts.size() >= 2)
        cv::polylines(
            panel, std::vector<std::vector<cv::Point>>{pts}, false, color, 1, cv::LINE_AA, kShift);
    };
    if (have_ref) series(scene.ref, options.ghost_color * 0.7);
    series(scene.q, options.backbone_color);
    const double xt = x_of(std::clamp(time, t0, t1));
    cv::line(panel,
             fixedPoint(Eigen::Vector2d(xt, y0 + 12)),
             fixedPoint(Eigen::Vector2d(xt, y0 + 12 + h)),
             cv::Scalar(0, 0, 200),
             1,
             cv::LINE_AA,
             kShift);
  }
}

}  // namespace

VectorX Scene::stateAt(double time) const {
  return interpolate(times, q, time);
}

VectorX Scene::referenceAt(double time) const {
  if (ref.rows() == 0) return VectorX::Zero(q.cols());
  return interpolate(times, ref, time);
}

Scene makeScene(const Model& model, std::vector<double> times, MatrixX q, MatrixX ref) {
  Scene s{model, std::move(times), std::move(q), std::move(ref), model.name};
  return s;
}

Expected<Scene> loadScene(const std::string& log_path, const std::string& robot) {
  auto log = runlog::readLog(log_path);
  if (!log) return log.error();
  std::string name = robot;
  if (name.empty()) {
    if (const auto it = log->metadata.find("robot"); it != log->metadata.end() && it->is_string())
      name = it->get<std::string>();
  }
  if (name.empty())
    return Error{fmt::format("{}: which robot? give --robot, or a sidecar {} with a \"robot\" key",
                             log_path,
                             runlog::sidecarPath(log_path))};
  auto description = loadRobot(name);
  if (!description) return description.error();
  auto model = buildModel(*description);
  if (!model) return model.error();
  auto layout = runlog::findColumns(log->table, *model, runlog::kTime | runlog::kState, log_path);
  if (!layout) return layout.error();
  const runlog::Table& table = log->table;
  if (table.rows < 1) return Error{log_path + ": no rows: expected at least 1"};
  const int nq = model->nq;
  Scene scene;
  scene.model = std::move(*model);
  scene.times.resize(static_cast<std::size_t>(table.rows));
  scene.q.resize(table.rows, nq);
  const bool have_ref =
      std::all_of(layout->ref.begin(), layout->ref.end(), [](int c) { return c >= 0; });
  if (have_ref) scene.ref.resize(table.rows, nq);
  for (int i = 0; i < table.rows; ++i) {
    const double t = table.at(i, layout->t);
    if (!std::isfinite(t) || (i > 0 && !(t > scene.times[static_cast<std::size_t>(i - 1)])))
      return Error{
          fmt::format("{}: row {}: column 't': {}: expected finite times increasing row by row",
                      log_path,
                      i + 2,
                      t)};
    scene.times[static_cast<std::size_t>(i)] = t;
    for (int k = 0; k < nq; ++k) {
      scene.q(i, k) = table.at(i, layout->q[static_cast<std::size_t>(k)]);
      if (!std::isfinite(scene.q(i, k)))
        return Error{fmt::format(
            "{}: row {}: column '{}': {}: expected a finite coordinate",
            log_path,
            i + 2,
            table.columns[static_cast<std::size_t>(layout->q[static_cast<std::size_t>(k)])],
            scene.q(i, k))};
      if (have_ref) scene.ref(i, k) = table.at(i, layout->ref[static_cast<std::size_t>(k)]);
    }
  }
  if (have_ref && !scene.ref.allFinite()) scene.ref.resize(0, 0);
  const auto slash = log_path.find_last_of('/');
  scene.title = slash == std::string::npos ? log_path : log_path.substr(slash + 1);
  return scene;
}

Matrix3X backbonePoints(const Model& model, const VectorX& q, int points_per_segment) {
  Data data(model);
  forwardKinematics(model, data, q);
  return sampleBackbone(model, data, q, points_per_segment);
}

Camera framingCamera(const Model& model,
                     int width_px,
                     int height_px,
                     double azimuth,
                     double elevation,
                     double distance) {
  const double height = restHeight(model);
  const Vector3 target = model.base * Vector3(0.0, 0.0, 0.5 * height);
  constexpr double kHfov = 0.7;
  const double vfov = 2.0 * std::atan(std::tan(0.5 * kHfov) * height_px / width_px);
  if (!(distance > 0.0)) distance = 0.5 * 1.6 * height / std::tan(0.5 * vfov);
  return orbitCamera(width_px, height_px, azimuth, elevation, distance, target, kHfov);
}

void drawMarker(cv::Mat& image, const Eigen::Vector2d& center, const RenderOptions& options) {
  const double r = options.marker_radius_px;
  cv::circle(image,
             fixedPoint(center),
             static_cast<int>(std::lround(r * kShiftScale)),
             options.marker_outer,
             cv::FILLED,
             cv::LINE_AA,
             kShift);
  cv::circle(image,
             fixedPoint(center),
             static_cast<int>(std::lround(0.45 * r * kShiftScale)),
             options.marker_inner,
             cv::FILLED,
             cv::LINE_AA,
             kShift);
}

cv::Mat renderMarker(int size_px, const RenderOptions& options, cv::Scalar background) {
  cv::Mat image(size_px, size_px, CV_8UC3, background);
  const double c = 0.5 * (size_px - 1);
  drawMarker(image, Eigen::Vector2d(c, c), options);
  return image;
}

cv::Mat renderFrame(const Scene& scene,
                    const Camera& camera,
                    double time,
                    const RenderOptions& options) {
  const int w = camera.intrinsics.width_px;
  const int h = camera.intrinsics.height_px;
  cv::Mat frame(h, w + std::max(0, options.panel_width_px), CV_8UC3, options.background);
  cv::Mat view = frame(cv::Rect(0, 0, w, h));
  if (!options.background_image.empty()) {
    cv::Mat bg = options.background_image;
    if (bg.channels() == 1) cv::cvtColor(bg, bg, cv::COLOR_GRAY2BGR);
    if (bg.size() != view.size()) cv::resize(bg, bg, view.size());
    bg.copyTo(view);
  }
  const Model& model = scene.model;
  if (options.ground) drawGround(view, camera, model);

  if (options.ghost && scene.ref.rows() > 0) {
    const VectorX ref = scene.referenceAt(time);
    drawPolyline(view,
                 camera,
                 backbonePoints(model, ref, options.points_per_segment),
                 options.ghost_color,
                 options.backbone_thickness_px + 4);
  }
  const VectorX q = scene.stateAt(time);
  Data data(model);
  forwardKinematics(model, data, q);
  if (options.platforms) {
    for (int i = 0; i < model.num_segments; ++i) {
      const double r = model.segments[static_cast<std::size_t>(i)].radius;
      if (i == 0) drawDisc(view, camera, data.segment_base[0], r, options.platform_color);
      drawDisc(
          view, camera, data.segment_tip[static_cast<std::size_t>(i)], r, options.platform_color);
    }
  }
  if (options.tendons) drawTendons(view, camera, model, data, q, options);
  const Matrix3X backbone = sampleBackbone(model, data, q, options.points_per_segment);
  drawPolyline(view, camera, backbone, options.backbone_color, options.backbone_thickness_px);
  if (const auto tip = camera.project(backbone.col(backbone.cols() - 1)))
    drawMarker(view, *tip, options);

  if (options.panel_width_px > 0) {
    cv::Mat panel = frame(cv::Rect(w, 0, options.panel_width_px, h));
    drawPanel(panel, scene, time, options);
  }
  return frame;
}

}  // namespace softshape::vision
