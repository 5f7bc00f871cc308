#pragma once
// The tip tracker (docs/tracking.md): OpenCV template matching with normalised cross-correlation
// (TM_CCOEFF_NORMED, as the thesis's §V-C), frame by frame in a window around the last position,
// the whole frame (or ROI) to acquire and re-acquire; the peak refined to sub-pixel by a 2-D
// quadratic fit of the 3 × 3 correlation values around it; the peak value is the confidence.

#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/vision/calibration.hpp"

namespace softshape::vision {

enum class TrackStatus { kTracked, kLost, kReacquired };
[[nodiscard]] const char* toString(TrackStatus status) noexcept;

struct TrackerOptions {
  /// Half-size [px] of the search margin around the last position (window = template + 2·margin).
  int search_margin_px{24};
  /// A match counts when its correlation peak is at least this.
  double min_confidence{0.6};
  /// A tracked position may move at most this far [px] from the previous frame's; a larger jump
  /// is taken for a false match (lost).
  double max_jump_px{20.0};
  /// Region of the frame searched (x, y, w, h) [px]; empty: the whole frame.
  cv::Rect roi{};
};

/// One frame's result; u, v are NaN when lost.
struct TrackSample {
  int frame{0};
  double time{0.0};  ///< [s] frame / fps
  double u{0.0};     ///< [px] marker centre (template centre)
  double v{0.0};
  double confidence{0.0};
  TrackStatus status{TrackStatus::kLost};
};

class TipTracker {
 public:
  /// `marker` is the template (gray or BGR, at least 5 × 5 px); its centre ((w−1)/2, (h−1)/2) is
  /// the reported point. Checks the options.
  [[nodiscard]] static Expected<TipTracker> create(const cv::Mat& marker,
                                                   const TrackerOptions& options);
  /// Tracks one frame (BGR or gray, larger than the template; the ROI must lie inside it).
  [[nodiscard]] TrackSample update(const cv::Mat& frame, int index, double time);

 private:
  TipTracker(cv::Mat marker, const TrackerOptions& options);
  struct Match {
    double u{0.0}, v{0.0}, score{-1.0};
  };
  [[nodiscard]] Match search(const cv::Mat& gray, const cv::Rect& region) const;

  cv::Mat marker_;  ///< 8-bit gray
  TrackerOptions options_;
  bool have_last_{false};
  bool lost_{true};
  bool acquired_once_{false};
  double last_u_{0.0}, last_v_{0.0};
};

/// The tracked tip of every frame of a video (any file cv::VideoCapture opens, or a folder of
/// PNG frames): errors name the file when it cannot be opened or has no frames, and the ROI when
/// it is not inside the frame.
[[nodiscard]] Expected<std::vector<TrackSample>> trackVideo(const std::string& video,
                                                            const cv::Mat& marker,
                                                            const TrackerOptions& options,
                                                            double fps_override = 0.0);

/// Frame `index` (from 0) of a video file or PNG-frames folder; errors name the file.
[[nodiscard]] Expected<cv::Mat> readFrame(const std::string& video, int index = 0);

/// A template for the tracker: the `size_px` square (odd, ≥ 5) of `frame` centred on the pixel
/// nearest `center` [px]; an error when it does not fit inside the frame.
[[nodiscard]] Expected<cv::Mat> cropTemplate(const cv::Mat& frame,
                                             const Eigen::Vector2d& center,
                                             int size_px);

/// tip.csv text (docs/tracking.md "tip.csv"): time, frame, u, v, x, y, z, confidence, status;
/// x, y, z from `calibration` (NaN without one, and where lost).
[[nodiscard]] std::string trackCsv(const std::vector<TrackSample>& samples,
                                   const Calibration* calibration);

/// One row of tip.csv read back.
struct TrackRow {
  double time{0.0};
  int frame{0};
  double u{0.0}, v{0.0};
  Vector3 xyz{Vector3::Constant(std::numeric_limits<double>::quiet_NaN())};
  double confidence{0.0};
  TrackStatus status{TrackStatus::kLost};
};
/// Reads tip.csv; errors "<file>:<line>: …".
[[nodiscard]] Expected<std::vector<TrackRow>> readTrackCsv(const std::string& path);

}  // namespace softshape::vision
