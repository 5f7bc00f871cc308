#pragma once
// Rendering of runs (docs/visualisation.md): the robot's backbone, tendons, platforms, tip
// marker and the reference shape as a ghost, seen through a Camera and drawn with OpenCV, beside a
// panel of the time series q and q̄. Every point comes from the library's kinematics
// (forwardKinematics, framePose, sampleBackbone).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"
#include "softshape/vision/camera.hpp"

namespace softshape::vision {

/// A run to render: the model and, per log row, the time, q and the reference q̄.
struct Scene {
  Model model;
  std::vector<double> times;  ///< [s], increasing
  MatrixX q;                  ///< rows × nq [rad | m]
  MatrixX ref;                ///< rows × nq (empty: no ghost, no reference in the panel)
  std::string title;          ///< shown in the panel (the log's name)

  /// q and q̄ at `time` (linear between rows, held beyond the ends).
  [[nodiscard]] VectorX stateAt(double time) const;
  [[nodiscard]] VectorX referenceAt(double time) const;
};

/// The scene of a run log (runlog::readLog) and its robot: the sidecar's robot unless `robot`
/// (a built-in name or a robot file) is given. Needs the columns t and q_<c>; ref_<c> when present.
[[nodiscard]] Expected<Scene> loadScene(const std::string& log_path, const std::string& robot = "");

/// A scene of given samples (tests, synthetic runs).
[[nodiscard]] Scene makeScene(const Model& model,
                              std::vector<double> times,
                              MatrixX q,
                              MatrixX ref = {});

struct RenderOptions {
  int panel_width_px{0};  ///< width of the time-series panel right of the view (0: no panel)
  int points_per_segment{32};
  bool ghost{true};  ///< the reference shape
  bool tendons{true};
  bool platforms{true};  ///< discs at the base and at every segment tip
  bool ground{true};     ///< a 0.05 m grid in the base plane
  double marker_radius_px{7.0};
  int backbone_thickness_px{3};
  cv::Scalar background{245, 245, 245};    ///< BGR, used when background_image is empty
  cv::Mat background_image;                ///< the view's background (its size = the camera's)
  cv::Scalar backbone_color{200, 80, 20};  ///< BGR
  cv::Scalar ghost_color{190, 190, 190};
  cv::Scalar tendon_color{40, 140, 40};
  cv::Scalar platform_color{150, 150, 150};
  cv::Scalar marker_outer{40, 0, 40};      ///< the tip marker: a dark disc …
  cv::Scalar marker_inner{255, 255, 255};  ///< … with a light centre of 45 % of its radius
  double t_start{0.0};                     ///< panel time axis [s]
  double t_end{0.0};  ///< panel time axis [s] (≤ t_start: the scene's whole time range)
};

/// The frame at `time` [s]: the camera's image size, plus the panel's width when
/// options.panel_width_px > 0. 8-bit BGR.
[[nodiscard]] cv::Mat renderFrame(const Scene& scene,
                                  const Camera& camera,
                                  double time,
                                  const RenderOptions& options);

/// The tip marker alone, centred at pixel ((size − 1)/2, (size − 1)/2) of a `size_px` square on
/// `background` (a template for the tracker).
[[nodiscard]] cv::Mat renderMarker(int size_px,
                                   const RenderOptions& options,
                                   cv::Scalar background);

/// Draws the marker centred at `center` [px] (sub-pixel, anti-aliased).
void drawMarker(cv::Mat& image, const Eigen::Vector2d& center, const RenderOptions& options);

/// World positions [m] of the backbone at q: 3 × (N·points_per_segment + 1), base to tip.
[[nodiscard]] Matrix3X backbonePoints(const Model& model, const VectorX& q, int points_per_segment);

/// An orbit camera (orbitCamera) that frames the robot: target at half its rest height, distance
/// so that 1.6 times the rest length fits the vertical field of view. Angles [rad].
[[nodiscard]] Camera framingCamera(const Model& model,
                                   int width_px,
                                   int height_px,
                                   double azimuth,
                                   double elevation,
                                   double distance = 0.0);

// ---- video output --------------------------------------------------------------------------

enum class VideoFormat { kMp4, kAvi, kGif, kFrames };
/// The format from the output path: ".mp4", ".avi", ".gif", else (a path ending in '/' or an
/// existing folder, or no extension) a folder of PNG files. Error for other extensions.
[[nodiscard]] Expected<VideoFormat> videoFormatOf(const std::string& path);

/// Receives frames one at a time and writes them: .mp4 (mp4v) and .avi (MJPG) by cv::VideoWriter
/// into a temporary file renamed over `path` at finish(); .gif by ffmpeg (found on PATH) from PNG
/// frames in a temporary folder; a folder gets frame_00000.png, frame_00001.png, ….
class VideoSink {
 public:
  /// Checks the output (an ffmpeg on PATH for .gif, a writable folder) before any frame is drawn.
  [[nodiscard]] static Expected<VideoSink> open(const std::string& path, double fps, cv::Size size);
  VideoSink(VideoSink&&) noexcept;
  VideoSink& operator=(VideoSink&&) noexcept;
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;
  ~VideoSink();
  [[nodiscard]] Status write(const cv::Mat& frame);
  /// Finishes the file (closes the writer, runs ffmpeg, renames); nothing is left on failure.
  [[nodiscard]] Status finish();
  [[nodiscard]] int frames() const { return frames_; }

 private:
  struct Impl;
  explicit VideoSink(Impl* impl);
  Impl* impl_{nullptr};
  int frames_{0};
};

/// The path of ffmpeg on PATH, empty when there is none.
[[nodiscard]] std::string findFfmpeg();

}  // namespace softshape::vision
