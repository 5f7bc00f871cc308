// The tracked tip against a log's model tip (softshape/vision/compare.hpp).
#include "softshape/vision/compare.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"

namespace softshape::vision {

namespace {

/// The tip at log time `t`, linear between rows and held beyond the ends.
Vector3 tipAt(const std::vector<double>& times, const Matrix3X& tips, double t) {
  if (t <= times.front()) return tips.col(0);
  if (t >= times.back()) return tips.col(tips.cols() - 1);
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  const auto i1 = static_cast<Index>(it - times.begin());
  const Index i0 = i1 - 1;
  const double t0 = times[static_cast<std::size_t>(i0)];
  const double t1 = times[static_cast<std::size_t>(i1)];
  const double w = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
  return (1.0 - w) * tips.col(i0) + w * tips.col(i1);
}

/// Umeyama (1991): the similarity (or rigid motion) T minimising Σ |T·src_i − dst_i|², 4 × 4.
Eigen::Matrix4d umeyama(const Matrix3X& src, const Matrix3X& dst, bool with_scale) {
  const Vector3 ms = src.rowwise().mean();
  const Vector3 md = dst.rowwise().mean();
  const Matrix3X cs = src.colwise() - ms;
  const Matrix3X cd = dst.colwise() - md;
  const auto n = static_cast<double>(src.cols());
  const Matrix3 sigma = cd * cs.transpose() / n;
  const Eigen::JacobiSVD<Matrix3> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vector3 d = Vector3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) d[2] = -1.0;
  const Matrix3 R = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  double s = 1.0;
  if (with_scale) {
    const double var = cs.colwise().squaredNorm().sum() / n;
    s = var > 0.0 ? svd.singularValues().dot(d) / var : 1.0;
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = s * R;
  T.topRightCorner<3, 1>() = md - s * R * ms;
  return T;
}

struct Fit {
  Eigen::Matrix4d T{Eigen::Matrix4d::Identity()};
  double rms{std::numeric_limits<double>::infinity()};  ///< track units
  Matrix3X model;                                       ///< model points of the pairs
};

Fit fitAt(double offset,
          const std::vector<double>& track_times,
          const Matrix3X& track,
          const std::vector<double>& log_times,
          const Matrix3X& tips,
          bool with_scale) {
  Fit fit;
  fit.model.resize(3, track.cols());
  for (Index i = 0; i < track.cols(); ++i)
    fit.model.col(i) = tipAt(log_times, tips, track_times[static_cast<std::size_t>(i)] + offset);
  fit.T = umeyama(fit.model, track, with_scale);
  const Matrix3X mapped =
      (fit.T.topLeftCorner<3, 3>() * fit.model).colwise() + fit.T.topRightCorner<3, 1>();
  fit.rms = std::sqrt((mapped - track).colwise().squaredNorm().mean());
  return fit;
}

}  // namespace

Matrix3X tipTrajectory(const Scene& scene) {
  const Model& model = scene.model;
  Data data(model);
  const VectorX zero = VectorX::Zero(model.nq);
  Matrix3X tips(3, scene.q.rows());
  for (Index i = 0; i < scene.q.rows(); ++i) {
    const VectorX q = scene.q.row(i).transpose();
    forwardKinematics(model, data, q, zero);
    tips.col(i) = data.segment_tip.back().translation();
  }
  return tips;
}

Expected<Comparison> compareTrack(const std::vector<TrackRow>& track,
                                  const Scene& scene,
                                  const CompareOptions& options) {
  if (scene.times.size() < 2) return Error{"the log has fewer than 2 rows: expected a run"};
  // Usable frames: tracked or re-acquired with a position.
  std::vector<const TrackRow*> usable;
  for (const TrackRow& r : track)
    if (r.status != TrackStatus::kLost && std::isfinite(r.u) && std::isfinite(r.v))
      usable.push_back(&r);
  if (usable.size() < 10)
    return Error{fmt::format("{} tracked frames: expected at least 10", usable.size())};
  const bool calibrated = std::all_of(
      usable.begin(), usable.end(), [](const TrackRow* r) { return r->xyz.allFinite(); });
  Matrix3X points(3, static_cast<Index>(usable.size()));
  std::vector<double> times;
  for (std::size_t i = 0; i < usable.size(); ++i) {
    const TrackRow& r = *usable[i];
    // Pixels as a right-handed plane (u right, −v up) so that a rotation can align them.
    points.col(static_cast<Index>(i)) = calibrated ? r.xyz : Vector3(r.u, -r.v, 0.0);
    times.push_back(r.time);
  }
  const Matrix3X tips = tipTrajectory(scene);
  {
    const Matrix3X centred = tips.colwise() - tips.rowwise().mean();
    const Eigen::JacobiSVD<Matrix3X> svd(centred);
    const Vector3 s = svd.singularValues() / std::sqrt(static_cast<double>(tips.cols()));
    if (s[0] < 1e-4)
      return Error{fmt::format(
          "the model's tip moves {:.3g} m (RMS) in the log: expected a motion of at least 0.1 mm "
          "to align the track with",
          s[0])};
    if (s[1] < 1e-3 * s[0])
      return Error{
          "the model's tip moves along a straight line in the log: the frame between "
          "track and robot is undetermined (expected a curved tip path)"};
  }
  const bool scale = !calibrated;
  double best_offset = options.fixed_offset_s;
  double offset_lo = best_offset;
  double offset_hi = best_offset;
  if (options.estimate_offset) {
    // A grid at half the finer of the two sampling periods, then golden-section refinement.
    double dt_log = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < scene.times.size(); ++i)
      dt_log = std::min(dt_log, scene.times[i] - scene.times[i - 1]);
    double dt_track = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < times.size(); ++i)
      if (times[i] > times[i - 1]) dt_track = std::min(dt_track, times[i] - times[i - 1]);
    const double h = std::max(1e-4, 0.5 * std::min(dt_log, dt_track));
    const double max = std::max(0.0, options.max_offset_s);
    double best = std::numeric_limits<double>::infinity();
    const auto steps = static_cast<int>(std::ceil(max / h));
    std::vector<double> grid;
    std::vector<double> cost;
    std::size_t best_index = 0;
    for (int k = -steps; k <= steps; ++k) {
      const double d = std::clamp(k * h, -max, max);
      const double rms = fitAt(d, times, points, scene.times, tips, scale).rms;
      grid.push_back(d);
      cost.push_back(rms);
      if (rms < best) {
        best = rms;
        best_offset = d;
        best_index = grid.size() - 1;
      }
    }
    // The offsets around the best whose fit is within 25 % of it (plus 1e-9 of the track's
    // spread, for noise-free data): how well the video determines the offset.
    const double spread =
        std::sqrt((points.colwise() - points.rowwise().mean()).colwise().squaredNorm().mean());
    const double level = 1.25 * best + 1e-9 * spread;
    std::size_t lo = best_index;
    std::size_t hi = best_index;
    while (lo > 0 && cost[lo - 1] <= level) --lo;
    while (hi + 1 < cost.size() && cost[hi + 1] <= level) ++hi;
    offset_lo = grid[lo];
    offset_hi = grid[hi];
    double a = std::max(-max, best_offset - h);
    double b = std::min(max, best_offset + h);
    const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = b - phi * (b - a);
    double x2 = a + phi * (b - a);
    double f1 = fitAt(x1, times, points, scene.times, tips, scale).rms;
    double f2 = fitAt(x2, times, points, scene.times, tips, scale).rms;
    for (int it = 0; it < 60 && b - a > 1e-6; ++it) {
      if (f1 < f2) {
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - phi * (b - a);
        f1 = fitAt(x1, times, points, scene.times, tips, scale).rms;
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + phi * (b - a);
        f2 = fitAt(x2, times, points, scene.times, tips, scale).rms;
      }
    }
    const double refined = 0.5 * (a + b);
    if (fitAt(refined, times, points, scene.times, tips, scale).rms <= best) best_offset = refined;
  }
  const Fit fit = fitAt(best_offset, times, points, scene.times, tips, scale);
  Comparison c;
  c.offset_s = best_offset;
  c.offset_range_s = {std::min(offset_lo, best_offset), std::max(offset_hi, best_offset)};
  c.calibrated = calibrated;
  const Matrix3 sR = fit.T.topLeftCorner<3, 3>();
  c.scale = scale ? std::cbrt(sR.determinant()) : 1.0;
  c.rotation = sR / c.scale;
  c.translation = fit.T.topRightCorner<3, 1>();
  c.m_per_px = calibrated ? options.m_per_px : 1.0 / c.scale;
  c.frames_used = static_cast<int>(usable.size());
  AxisError& e = c.error;
  double sum_norm = 0.0;
  double sum_sq = 0.0;
  double sum_px = 0.0;
  for (Index i = 0; i < points.cols(); ++i) {
    // The tracked tip in the robot frame against the model's.
    const Vector3 tracked = c.rotation.transpose() * (points.col(i) - c.translation) / c.scale;
    const Vector3 err = tracked - fit.model.col(i);
    e.mean_abs += err.cwiseAbs();
    e.max_abs = e.max_abs.cwiseMax(err.cwiseAbs());
    const double n = err.norm();
    sum_norm += n;
    sum_sq += n * n;
    e.max_norm = std::max(e.max_norm, n);
    const double px = c.m_per_px > 0.0 ? n / c.m_per_px : std::numeric_limits<double>::quiet_NaN();
    sum_px += px;
    c.max_px = std::max(c.max_px, px);
  }
  const auto n = static_cast<double>(points.cols());
  e.mean_abs /= n;
  e.mean_norm = sum_norm / n;
  e.rms_norm = std::sqrt(sum_sq / n);
  c.mean_px = sum_px / n;
  if (!(c.m_per_px > 0.0)) c.max_px = std::numeric_limits<double>::quiet_NaN();
  return c;
}

}  // namespace softshape::vision
