#pragma once
// The pinhole camera of the vision module (docs/tracking.md "Frames"): intrinsics in pixels with
// optional Brown–Conrady distortion, extrinsics world → camera. The camera frame is OpenCV's:
// x to the right of the image, y down, z along the optical axis; pixel (u, v) = (0, 0) is the
// centre of the top-left pixel. The world frame is the robot's (docs/conventions.md: z up, the
// base at the origin, the backbone along +z of the base frame).

#include <array>
#include <optional>
#include <string>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"

namespace softshape::vision {

/// Pinhole intrinsics [px] and distortion (k1, k2, p1, p2, k3; OpenCV's order, all 0 = none).
struct Intrinsics {
  int width_px{320};
  int height_px{240};
  double fx_px{400.0};
  double fy_px{400.0};
  double cx_px{159.5};
  double cy_px{119.5};
  std::array<double, 5> distortion{};
  [[nodiscard]] bool distorted() const;
};

/// A calibrated camera: p_camera = R_cw · p_world + t_cw [m].
struct Camera {
  Intrinsics intrinsics;
  Matrix3 R_cw{Matrix3::Identity()};  ///< world → camera rotation
  Vector3 t_cw{Vector3::Zero()};      ///< world → camera translation [m]

  /// The camera centre in the world frame [m].
  [[nodiscard]] Vector3 center() const;
  /// Pixel of a world point, nullopt when it is not in front of the camera (z_camera ≤ 1 mm).
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Vector3& p_world) const;
  /// Unit direction (world frame) of the ray through pixel (u, v), distortion removed.
  [[nodiscard]] Vector3 rayDirection(const Eigen::Vector2d& pixel) const;
};

/// A virtual orbit camera looking at `target` [m] from `distance` [m], at `azimuth` [rad] about
/// world +z from +x (0: the camera on +x looking toward −x; π/2: on +y) and `elevation` [rad]
/// above the world x–y plane; the image's up is world +z. The focal length follows from the
/// horizontal field of view `hfov` [rad] (square pixels, principal point at the image centre).
[[nodiscard]] Camera orbitCamera(int width_px,
                                 int height_px,
                                 double azimuth,
                                 double elevation,
                                 double distance,
                                 const Vector3& target,
                                 double hfov = 0.7);

/// The point of the plane {x : n·(x − p0) = 0} hit by the ray through `pixel`, nullopt when the
/// ray is parallel to the plane or the plane is behind the camera.
[[nodiscard]] std::optional<Vector3> intersectPlane(const Camera& camera,
                                                    const Eigen::Vector2d& pixel,
                                                    const Vector3& plane_point,
                                                    const Vector3& plane_normal);

}  // namespace softshape::vision
