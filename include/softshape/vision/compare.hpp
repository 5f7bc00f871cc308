#pragma once
// The tracked tip against the model's tip of a run log (docs/tracking.md "Comparison"): the time
// offset between video and log, the frame between the camera's coordinates and the robot's (a
// rotation and translation by least squares, Umeyama; with a scale when the track is in pixels),
// and the error per axis and as a norm, mean and max, in metres and pixels.

#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/vision/render.hpp"
#include "softshape/vision/tracker.hpp"

namespace softshape::vision {

struct CompareOptions {
  double max_offset_s{2.0};    ///< the time offset is searched in [−max, +max] [s]
  double fixed_offset_s{0.0};  ///< used when !estimate_offset
  bool estimate_offset{true};
  /// Metres per pixel to state errors of a calibrated track in pixels (0: from the alignment).
  double m_per_px{0.0};
};

struct AxisError {
  Vector3 mean_abs{Vector3::Zero()};  ///< [m] per robot axis x, y, z
  Vector3 max_abs{Vector3::Zero()};
  double mean_norm{0.0};  ///< [m]
  double max_norm{0.0};   ///< [m]
  double rms_norm{0.0};   ///< [m]
};

struct Comparison {
  double offset_s{0.0};  ///< log time = video time + offset [s]
  /// The offsets [s] (lo, hi) around offset_s whose alignment fits within 25 % of the best RMS:
  /// a wide range means the video does not determine the offset (docs/tracking.md).
  Eigen::Vector2d offset_range_s{Eigen::Vector2d::Zero()};
  bool calibrated{false};  ///< the track gave x, y, z [m]; otherwise pixels (scale estimated)
  Matrix3 rotation{Matrix3::Identity()};  ///< robot frame → track frame
  Vector3 translation{Vector3::Zero()};   ///< [m or px]
  double scale{1.0};                      ///< track units per metre (1 when calibrated)
  double m_per_px{0.0};                   ///< [m/px] used for the pixel figures
  int frames_used{0};   ///< tracked or re-acquired frames inside the log's time range
  AxisError error;      ///< in the robot frame [m]
  double mean_px{0.0};  ///< mean norm error [px]
  double max_px{0.0};   ///< max norm error [px]
};

/// The model's tip [m] (world frame) at every log row of the scene.
[[nodiscard]] Matrix3X tipTrajectory(const Scene& scene);

/// Compares tracked rows with the scene's tip. Needs ≥ 10 usable frames and a tip path that is
/// not a point or a straight line (the frame is then undetermined).
[[nodiscard]] Expected<Comparison> compareTrack(const std::vector<TrackRow>& track,
                                                const Scene& scene,
                                                const CompareOptions& options);

}  // namespace softshape::vision
