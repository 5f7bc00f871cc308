#pragma once
// Calibration of the tip tracker (docs/tracking.md "Calibration"): either a scale [m/px] in the
// image plane (from two marked points and their distance, from a fronto-parallel checkerboard or
// given), or a full camera (checkerboard images → intrinsics; one board pose → extrinsics) with the
// plane the tip moves in, so that a pixel becomes a 3-D point (ray–plane intersection). One YAML
// format holds both (calib.yaml; the camera file of `softshape render --camera`).

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/vision/camera.hpp"

namespace softshape::vision {

enum class CalibrationKind { kScale, kCamera };

/// What calib.yaml holds.
struct Calibration {
  CalibrationKind kind{CalibrationKind::kScale};
  /// kScale: metres per pixel, and the pixel of the origin of the image-plane coordinates: a pixel
  /// (u, v) is x = (u − u0)·s, y = 0, z = −(v − v0)·s [m] (x to the right, z up).
  double m_per_px{0.0};
  Eigen::Vector2d origin_px{Eigen::Vector2d::Zero()};
  /// kCamera: the camera (world = the board frame of the pose image unless stated) and the tip
  /// plane {x : n·(x − p0) = 0} in that frame.
  Camera camera;
  Vector3 plane_point{Vector3::Zero()};    ///< p0 [m]
  Vector3 plane_normal{Vector3::UnitZ()};  ///< n (unit)
  double rms_reprojection_px{0.0};         ///< informative: calibrateCamera's RMS [px]
  int images{0};                           ///< informative: board images used
};

/// The tip position [m] of a tracked pixel: the image-plane coordinates (kScale) or the ray–plane
/// intersection (kCamera); nullopt when the ray misses the plane.
[[nodiscard]] std::optional<Vector3> pixelToWorld(const Calibration& calibration,
                                                  const Eigen::Vector2d& pixel);

/// The metres a pixel spans at the tip (kScale: m_per_px; kCamera: the distance from the camera to
/// the plane along the optical axis over the mean focal length), to state errors in pixels.
[[nodiscard]] double metresPerPixel(const Calibration& calibration);

/// A scale calibration from two marked pixels `a`, `b` and their distance [m] (> 0, the pixels
/// at least 1 px apart).
[[nodiscard]] Expected<Calibration> scaleFromPoints(const Eigen::Vector2d& a,
                                                    const Eigen::Vector2d& b,
                                                    double distance_m);

/// A checkerboard: inner corners per row and column, square side [m].
struct Checkerboard {
  int columns{7};  ///< inner corners along a row
  int rows{6};     ///< inner corners along a column (one count even, the other odd)
  double square_m{0.02};
  /// Corner positions in the board frame [m]: (c·s, r·s, 0), row-major.
  [[nodiscard]] std::vector<cv::Point3f> corners() const;
};

/// The inner corners of `board` in `image` (findChessboardCorners, refined to sub-pixel with
/// cornerSubPix); the Error names `name` when the board is not found.
[[nodiscard]] Expected<std::vector<cv::Point2f>> findBoard(const cv::Mat& image,
                                                           const Checkerboard& board,
                                                           const std::string& name);

/// A scale calibration from one image of a board held fronto-parallel in the tip's plane: the
/// mean corner spacing along rows and columns; the origin is the first corner.
[[nodiscard]] Expected<Calibration> scaleFromCheckerboard(const cv::Mat& image,
                                                          const Checkerboard& board,
                                                          const std::string& name);

/// A camera calibration from board images (≥ 3 poses; calibrateCamera), the extrinsics from the
/// board in `images[pose_index]` (solvePnP): the world frame is that board's frame, and the tip
/// plane is the board's plane z = 0 unless changed afterwards. Names are for messages.
[[nodiscard]] Expected<Calibration> calibrateCheckerboard(const std::vector<cv::Mat>& images,
                                                          const std::vector<std::string>& names,
                                                          const Checkerboard& board,
                                                          std::size_t pose_index = 0);

/// calib.yaml text of `calibration` (docs/tracking.md "calib.yaml").
[[nodiscard]] std::string calibrationYaml(const Calibration& calibration);
/// Writes calibrationYaml() atomically.
[[nodiscard]] Status writeCalibration(const std::string& path, const Calibration& calibration);
/// Parses calib.yaml text; errors "<source>:<line>:<col>: field '<path>': value <v>: expected …".
[[nodiscard]] Expected<Calibration> parseCalibration(const std::string& text,
                                                     const std::string& source);
/// Reads and parses a calib.yaml file.
[[nodiscard]] Expected<Calibration> readCalibration(const std::string& path);

}  // namespace softshape::vision
