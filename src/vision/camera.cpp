// The pinhole camera (softshape/vision/camera.hpp).
#include "softshape/vision/camera.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

namespace softshape::vision {

bool Intrinsics::distorted() const {
  return std::any_of(distortion.begin(), distortion.end(), [](double d) { return d != 0.0; });
}

Vector3 Camera::center() const {
  return -R_cw.transpose() * t_cw;
}

std::optional<Eigen::Vector2d> Camera::project(const Vector3& p_world) const {
  const Vector3 p = R_cw * p_world + t_cw;
  if (p.z() <= 1e-3) return std::nullopt;
  double x = p.x() / p.z();
  double y = p.y() / p.z();
  if (intrinsics.distorted()) {
    // Brown–Conrady, OpenCV's order (k1, k2, p1, p2, k3).
    const auto& d = intrinsics.distortion;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
    x = xd;
    y = yd;
  }
  return Eigen::Vector2d(intrinsics.fx_px * x + intrinsics.cx_px,
                         intrinsics.fy_px * y + intrinsics.cy_px);
}

Vector3 Camera::rayDirection(const Eigen::Vector2d& pixel) const {
  double x = (pixel.x() - intrinsics.cx_px) / intrinsics.fx_px;
  double y = (pixel.y() - intrinsics.cy_px) / intrinsics.fy_px;
  if (intrinsics.distorted()) {
    const cv::Matx33d K(intrinsics.fx_px,
                        0.0,
                        intrinsics.cx_px,
                        0.0,
                        intrinsics.fy_px,
                        intrinsics.cy_px,
                        0.0,
                        0.0,
                        1.0);
    const std::vector<cv::Point2d> in{{pixel.x(), pixel.y()}};
    std::vector<cv::Point2d> out;
    const std::vector<double> dist(intrinsics.distortion.begin(), intrinsics.distortion.end());
    cv::undistortPoints(in, out, K, dist);
    x = out[0].x;
    y = out[0].y;
  }
  return (R_cw.transpose() * Vector3(x, y, 1.0)).normalized();
}

Camera orbitCamera(int width_px,
                   int height_px,
                   double azimuth,
                   double elevation,
                   double distance,
                   const Vector3& target,
                   double hfov) {
  Camera camera;
  Intrinsics& in = camera.intrinsics;
  in.width_px = width_px;
  in.height_px = height_px;
  in.fx_px = 0.5 * width_px / std::tan(0.5 * hfov);
  in.fy_px = in.fx_px;
  in.cx_px = 0.5 * (width_px - 1);
  in.cy_px = 0.5 * (height_px - 1);
  const Vector3 offset(std::cos(elevation) * std::cos(azimuth),
                       std::cos(elevation) * std::sin(azimuth),
                       std::sin(elevation));
  const Vector3 c = target + distance * offset;
  const Vector3 forward = -offset;
  Vector3 right = forward.cross(Vector3::UnitZ());
  // Looking straight down or up: the image's right is world +y rotated by the azimuth.
  if (right.norm() < 1e-9) right = Vector3(-std::sin(azimuth), std::cos(azimuth), 0.0);
  right.normalize();
  const Vector3 down = forward.cross(right);
  camera.R_cw.row(0) = right.transpose();
  camera.R_cw.row(1) = down.transpose();
  camera.R_cw.row(2) = forward.transpose();
  camera.t_cw = -camera.R_cw * c;
  return camera;
}

std::optional<Vector3> intersectPlane(const Camera& camera,
                                      const Eigen::Vector2d& pixel,
                                      const Vector3& plane_point,
                                      const Vector3& plane_normal) {
  const Vector3 origin = camera.center();
  const Vector3 dir = camera.rayDirection(pixel);
  const double denom = plane_normal.dot(dir);
  if (std::abs(denom) < 1e-12) return std::nullopt;
  const double s = plane_normal.dot(plane_point - origin) / denom;
  if (s <= 0.0) return std::nullopt;
  return origin + s * dir;
}

}  // namespace softshape::vision
