// The tip tracker (softshape/vision/tracker.hpp).
#include "softshape/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "softshape/core/text.hpp"

namespace softshape::vision {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

cv::Mat toGray8(const cv::Mat& image) {
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  } else {
    gray = image;
  }
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  return gray;
}

/// Sub-pixel offset of the peak at the centre of a 3 × 3 patch of scores: the stationary point of
/// the least-squares quadratic f = a + b x + c y + d x² + e x y + g y² over the nine values; the
/// separate 1-D parabolas when that is not a maximum within half a pixel.
Eigen::Vector2d refinePeak(const cv::Mat& scores, cv::Point peak) {
  double f[3][3];
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) f[dy + 1][dx + 1] = scores.at<float>(peak.y + dy, peak.x + dx);
  // Closed-form least squares on the 3 × 3 grid x, y ∈ {−1, 0, 1}.
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const double v = f[dy + 1][dx + 1];
      sx += dx * v;
      sy += dy * v;
      sxx += dx * dx * v;
      syy += dy * dy * v;
      sxy += dx * dy * v;
    }
  double total = 0;
  for (auto& row : f)
    for (double v : row) total += v;
  const double b = sx / 6.0;
  const double c = sy / 6.0;
  const double e = sxy / 4.0;
  // Σx² v = 6a + 6d + 4g … solved for d, g with Σv = 9a + 6d + 6g.
  const double d = (sxx - total * 2.0 / 3.0) / 2.0;
  const double g = (syy - total * 2.0 / 3.0) / 2.0;
  const double det = 4.0 * d * g - e * e;
  if (d < 0.0 && det > 0.0) {
    const double x = (-2.0 * g * b + e * c) / det;
    const double y = (-2.0 * d * c + e * b) / det;
    if (std::abs(x) <= 0.75 && std::abs(y) <= 0.75) return {x, y};
  }
  const auto parabola = [](double l, double m, double r) {
    const double den = l - 2.0 * m + r;
    if (den >= 0.0) return 0.0;
    return std::clamp(0.5 * (l - r) / den, -0.5, 0.5);
  };
  return {parabola(f[1][0], f[1][1], f[1][2]), parabola(f[0][1], f[1][1], f[2][1])};
}

}  // namespace

const char* toString(TrackStatus status) noexcept {
  switch (status) {
    case TrackStatus::kTracked:
      return "tracked";
    case TrackStatus::kLost:
      return "lost";
    case TrackStatus::kReacquired:
      return "reacquired";
  }
  return "lost";
}

TipTracker::TipTracker(cv::Mat marker, const TrackerOptions& options)
    : marker_(std::move(marker)), options_(options) {}

Expected<TipTracker> TipTracker::create(const cv::Mat& marker, const TrackerOptions& options) {
  if (marker.empty()) return Error{"the template is empty: expected an image of the tip marker"};
  if (marker.cols < 5 || marker.rows < 5)
    return Error{fmt::format(
        "the template is {}x{} px: expected at least 5x5 px", marker.cols, marker.rows)};
  if (options.search_margin_px < 1)
    return Error{
        fmt::format("search margin {} px: expected an integer >= 1 px", options.search_margin_px)};
  if (!(options.min_confidence > -1.0 && options.min_confidence <= 1.0))
    return Error{
        fmt::format("minimum confidence {}: expected a number in (-1, 1]", options.min_confidence)};
  if (!(options.max_jump_px > 0.0))
    return Error{fmt::format("maximum jump {} px: expected a number > 0 px", options.max_jump_px)};
  cv::Mat gray = toGray8(marker).clone();
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(gray, mean, stddev);
  if (stddev[0] < 1.0)
    return Error{"the template is flat (no contrast): expected an image of the tip marker"};
  return TipTracker(std::move(gray), options);
}

TipTracker::Match TipTracker::search(const cv::Mat& gray, const cv::Rect& region) const {
  Match best;
  if (region.width < marker_.cols || region.height < marker_.rows) return best;
  cv::Mat scores;
  cv::matchTemplate(gray(region), marker_, scores, cv::TM_CCOEFF_NORMED);
  cv::patchNaNs(scores, -1.0);
  double max_value = 0.0;
  cv::Point peak;
  cv::minMaxLoc(scores, nullptr, &max_value, nullptr, &peak);
  Eigen::Vector2d sub = Eigen::Vector2d::Zero();
  if (peak.x >= 1 && peak.y >= 1 && peak.x + 1 < scores.cols && peak.y + 1 < scores.rows)
    sub = refinePeak(scores, peak);
  best.u = region.x + peak.x + sub.x() + 0.5 * (marker_.cols - 1);
  best.v = region.y + peak.y + sub.y() + 0.5 * (marker_.rows - 1);
  best.score = max_value;
  return best;
}

TrackSample TipTracker::update(const cv::Mat& frame, int index, double time) {
  const cv::Mat gray = toGray8(frame);
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  const cv::Rect full = options_.roi.area() > 0 ? (options_.roi & whole) : whole;
  TrackSample s;
  s.frame = index;
  s.time = time;
  const auto accept = [&](const Match& m, TrackStatus status) {
    s.u = m.u;
    s.v = m.v;
    s.confidence = m.score;
    s.status = status;
    last_u_ = m.u;
    last_v_ = m.v;
    have_last_ = true;
    lost_ = false;
    acquired_once_ = true;
  };
  const auto lose = [&](double score) {
    s.u = kNaN;
    s.v = kNaN;
    s.confidence = score;
    s.status = TrackStatus::kLost;
    lost_ = true;
  };
  const double thr = options_.min_confidence;
  if (!lost_ && have_last_) {
    const int m = options_.search_margin_px;
    const cv::Rect window(static_cast<int>(std::lround(last_u_ - 0.5 * (marker_.cols - 1))) - m,
                          static_cast<int>(std::lround(last_v_ - 0.5 * (marker_.rows - 1))) - m,
                          marker_.cols + 2 * m,
                          marker_.rows + 2 * m);
    const auto jump = [&](const Match& x) { return std::hypot(x.u - last_u_, x.v - last_v_); };
    const Match local = search(gray, window & full);
    if (local.score >= thr && jump(local) <= options_.max_jump_px) {
      accept(local, TrackStatus::kTracked);
      return s;
    }
    const Match global = search(gray, full);
    if (global.score >= thr && jump(global) <= options_.max_jump_px) {
      accept(global, TrackStatus::kTracked);
      return s;
    }
    lose(std::max(local.score, global.score));
    return s;
  }
  const Match global = search(gray, full);
  if (global.score >= thr) {
    accept(global, acquired_once_ ? TrackStatus::kReacquired : TrackStatus::kTracked);
  } else {
    lose(global.score);
  }
  return s;
}

Expected<std::vector<TrackSample>> trackVideo(const std::string& video,
                                              const cv::Mat& marker,
                                              const TrackerOptions& options,
                                              double fps_override) {
  std::error_code ec;
  if (!fs::exists(video, ec)) return Error{video + ": no such video file or frames folder"};
  auto tracker = TipTracker::create(marker, options);
  if (!tracker) return tracker.error();
  std::vector<std::string> frames;  // a folder of PNG frames
  cv::VideoCapture capture;
  double fps = fps_override;
  if (fs::is_directory(video, ec)) {
    for (const auto& entry : fs::directory_iterator(video, ec))
      if (entry.path().extension() == ".png") frames.push_back(entry.path().string());
    std::sort(frames.begin(), frames.end());
    if (frames.empty()) return Error{video + ": a folder without .png frames"};
    if (!(fps > 0.0)) fps = 25.0;
  } else {
    if (!capture.open(video) || !capture.isOpened())
      return Error{video + ": OpenCV cannot open it as a video"};
    if (!(fps > 0.0)) fps = capture.get(cv::CAP_PROP_FPS);
    if (!(fps > 0.0) || !std::isfinite(fps))
      return Error{video + ": the video states no frame rate: give --fps"};
  }
  std::vector<TrackSample> samples;
  cv::Mat frame;
  for (int index = 0;; ++index) {
    if (!frames.empty()) {
      if (static_cast<std::size_t>(index) >= frames.size()) break;
      frame = cv::imread(frames[static_cast<std::size_t>(index)], cv::IMREAD_COLOR);
      if (frame.empty())
        return Error{frames[static_cast<std::size_t>(index)] + ": not a readable PNG"};
    } else if (!capture.read(frame) || frame.empty()) {
      break;
    }
    if (index == 0) {
      const cv::Rect whole(0, 0, frame.cols, frame.rows);
      if (options.roi.area() > 0 && (options.roi & whole) != options.roi)
        return Error{fmt::format(
            "ROI {},{},{},{}: outside the {}x{} px frame of {}: expected x >= 0, y >= 0, "
            "x + w <= {}, y + h <= {}",
            options.roi.x,
            options.roi.y,
            options.roi.width,
            options.roi.height,
            frame.cols,
            frame.rows,
            video,
            frame.cols,
            frame.rows)};
      const cv::Rect area = options.roi.area() > 0 ? options.roi : whole;
      if (area.width < marker.cols || area.height < marker.rows)
        return Error{fmt::format(
            "the template ({}x{} px) is larger than the searched {}x{} px of {}: expected a "
            "template smaller than the frame or ROI",
            marker.cols,
            marker.rows,
            area.width,
            area.height,
            video)};
    }
    samples.push_back(tracker->update(frame, index, index / fps));
  }
  if (samples.empty()) return Error{video + ": no frames"};
  return samples;
}

Expected<cv::Mat> readFrame(const std::string& video, int index) {
  std::error_code ec;
  if (!fs::exists(video, ec)) return Error{video + ": no such video file or frames folder"};
  if (fs::is_directory(video, ec)) {
    std::vector<std::string> frames;
    for (const auto& entry : fs::directory_iterator(video, ec))
      if (entry.path().extension() == ".png") frames.push_back(entry.path().string());
    std::sort(frames.begin(), frames.end());
    if (index < 0 || static_cast<std::size_t>(index) >= frames.size())
      return Error{
          fmt::format("{}: frame {}: the folder has {} .png frames", video, index, frames.size())};
    cv::Mat frame = cv::imread(frames[static_cast<std::size_t>(index)], cv::IMREAD_COLOR);
    if (frame.empty())
      return Error{frames[static_cast<std::size_t>(index)] + ": not a readable PNG"};
    return frame;
  }
  cv::VideoCapture capture;
  if (!capture.open(video) || !capture.isOpened())
    return Error{video + ": OpenCV cannot open it as a video"};
  cv::Mat frame;
  for (int k = 0; k <= index; ++k)
    if (!capture.read(frame) || frame.empty())
      return Error{fmt::format("{}: frame {}: the video has {} frames", video, index, k)};
  return frame;
}

Expected<cv::Mat> cropTemplate(const cv::Mat& frame, const Eigen::Vector2d& center, int size_px) {
  if (size_px < 5 || size_px % 2 == 0)
    return Error{fmt::format("template size {} px: expected an odd number >= 5 px", size_px)};
  const int half = size_px / 2;
  const cv::Rect box(static_cast<int>(std::lround(center.x())) - half,
                     static_cast<int>(std::lround(center.y())) - half,
                     size_px,
                     size_px);
  if ((box & cv::Rect(0, 0, frame.cols, frame.rows)) != box)
    return Error{fmt::format(
        "a {} px square around ({}, {}) px: outside the {}x{} px frame: expected a centre at "
        "least {} px from every edge",
        size_px,
        center.x(),
        center.y(),
        frame.cols,
        frame.rows,
        half)};
  return frame(box).clone();
}

std::string trackCsv(const std::vector<TrackSample>& samples, const Calibration* calibration) {
  std::string out = "time,frame,u,v,x,y,z,confidence,status\n";
  for (const TrackSample& s : samples) {
    Vector3 xyz = Vector3::Constant(kNaN);
    if (calibration != nullptr && s.status != TrackStatus::kLost)
      if (auto p = pixelToWorld(*calibration, Eigen::Vector2d(s.u, s.v))) xyz = *p;
    const auto num = [](double v) {
      return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("nan");
    };
    out += fmt::format("{:.10g},{},{},{},{},{},{},{:.6f},{}\n",
                       s.time,
                       s.frame,
                       num(s.u),
                       num(s.v),
                       num(xyz.x()),
                       num(xyz.y()),
                       num(xyz.z()),
                       s.confidence,
                       toString(s.status));
  }
  return out;
}

Expected<std::vector<TrackRow>> readTrackCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot read the tracked tip CSV"};
  std::string line;
  if (!std::getline(in, line)) return Error{path + ":1: empty file: expected a tip.csv header"};
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::string header = "time,frame,u,v,x,y,z,confidence,status";
  if (line != header)
    return Error{fmt::format("{}:1: header '{}': expected '{}'", path, excerpt(line, 80), header)};
  std::vector<TrackRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    if (fields.size() != 9)
      return Error{
          fmt::format("{}:{}: {} fields: expected 9 ({})", path, number, fields.size(), header)};
    double values[8];
    for (int k = 0; k < 8; ++k) {
      char* end = nullptr;
      const std::string& f = fields[static_cast<std::size_t>(k)];
      values[k] = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size())
        return Error{fmt::format(
            "{}:{}: field {} '{}': expected a number", path, number, k + 1, excerpt(f, 40))};
    }
    TrackRow r;
    r.time = values[0];
    r.frame = static_cast<int>(values[1]);
    r.u = values[2];
    r.v = values[3];
    r.xyz = Vector3(values[4], values[5], values[6]);
    r.confidence = values[7];
    const std::string& st = fields[8];
    if (st == "tracked") {
      r.status = TrackStatus::kTracked;
    } else if (st == "reacquired") {
      r.status = TrackStatus::kReacquired;
    } else if (st == "lost") {
      r.status = TrackStatus::kLost;
    } else {
      return Error{fmt::format("{}:{}: status '{}': expected tracked, lost or reacquired",
                               path,
                               number,
                               excerpt(st, 40))};
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace softshape::vision
