// `softshape track`: the tip in camera video by template matching (TM_CCOEFF_NORMED, the thesis's
// §V-C), its calibration, and the comparison of a tracked tip with a run log's model tip
// (docs/tracking.md). Three modes:
//   softshape track VIDEO --template tip.png [--roi x,y,w,h] [--calib calib.yaml] --out tip.csv
//   softshape track --calibrate --out calib.yaml (--scale S | --points u1,v1,u2,v2 --distance D |
//                   --checkerboard IMG... --board CxR --square S [--scale-only] [--pose-image K])
//   softshape track TIP.csv --compare LOG [--calib calib.yaml] [--offset S | --max-offset S]
//   softshape track VIDEO --crop-template u,v [--template-size 21] [--frame K] --out tip.png
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/runlog/log.hpp"
#include "softshape/vision/calibration.hpp"
#include "softshape/vision/compare.hpp"
#include "softshape/vision/render.hpp"
#include "softshape/vision/tracker.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

namespace vi = vision;

struct TrackArgs {
  std::string input;
  std::string marker;
  std::string roi;
  std::string calib;
  std::string out;
  double min_confidence{0.6};
  int search_margin{24};
  double max_jump{20.0};
  double fps{0.0};
  bool force{false};
  // calibration
  bool calibrate{false};
  double scale{0.0};
  std::string origin;
  std::string points;
  double distance{0.0};
  std::vector<std::string> boards;
  std::string board{"7x6"};
  double square{0.0};
  bool scale_only{false};
  int pose_image{0};
  // comparison
  std::string compare;
  std::string robot;
  double max_offset{2.0};
  double offset{std::nan("")};
  bool json{false};
  // template cropping
  std::string crop;
  int template_size{21};
  int frame{0};
};

int fail(const std::string& message, int code = kExitUsage) {
  std::fprintf(stderr, "softshape track: %s\n", message.c_str());
  return code;
}

Expected<cv::Rect> parseRoi(const std::string& text) {
  auto v = parseVector("--roi", text, 4);
  if (!v) return v.error();
  for (int k = 0; k < 4; ++k)
    if ((*v)[k] != std::floor((*v)[k]) || (*v)[k] < 0 || (*v)[k] > 1e5 || (k >= 2 && (*v)[k] < 1))
      return Error{fmt::format(
          "option --roi: value '{}': expected x,y,w,h in whole pixels (x, y >= 0; w, h >= 1)",
          text)};
  return cv::Rect(static_cast<int>((*v)[0]),
                  static_cast<int>((*v)[1]),
                  static_cast<int>((*v)[2]),
                  static_cast<int>((*v)[3]));
}

Expected<vi::Checkerboard> parseBoard(const std::string& text, double square) {
  const auto x = text.find('x');
  const auto c = x == std::string::npos ? std::nullopt : parseDecimal(text.substr(0, x));
  const auto r = x == std::string::npos ? std::nullopt : parseDecimal(text.substr(x + 1));
  if (!c || !r || *c != std::floor(*c) || *r != std::floor(*r) || *c < 3 || *r < 3 || *c > 50 ||
      *r > 50 || std::fmod(*c + *r, 2.0) == 0.0)
    return Error{fmt::format(
        "option --board: value '{}': expected CxR inner corners, each 3..50, one even and one odd "
        "(e.g. 7x6)",
        text)};
  if (!(square > 0.0))
    return Error{"option --square: required with --checkerboard: the square side [m], > 0"};
  vi::Checkerboard b;
  b.columns = static_cast<int>(*c);
  b.rows = static_cast<int>(*r);
  b.square_m = square;
  return b;
}

int runCalibrate(const TrackArgs& a, const CLI::App& cmd) {
  if (a.out.empty()) return fail("option --out: required: the calib.yaml to write");
  if (auto s = checkOutputFile("--out", a.out, a.force); !s) return fail(s.message());
  const int modes = (cmd.count("--scale") > 0 ? 1 : 0) + (!a.points.empty() ? 1 : 0) +
                    (!a.boards.empty() ? 1 : 0);
  if (modes != 1)
    return fail(
        "--calibrate: give exactly one of --scale, --points (with --distance) or "
        "--checkerboard (with --board and --square)");
  vi::Calibration calib;
  if (cmd.count("--scale") > 0) {
    calib.kind = vi::CalibrationKind::kScale;
    calib.m_per_px = a.scale;
    if (!a.origin.empty()) {
      auto o = parseVector("--origin", a.origin, 2);
      if (!o) return fail(o.error().message);
      calib.origin_px = Eigen::Vector2d((*o)[0], (*o)[1]);
    }
  } else if (!a.points.empty()) {
    auto p = parseVector("--points", a.points, 4);
    if (!p) return fail(p.error().message);
    if (cmd.count("--distance") == 0)
      return fail("option --distance: required with --points: the distance between them [m]");
    auto c = vi::scaleFromPoints(
        Eigen::Vector2d((*p)[0], (*p)[1]), Eigen::Vector2d((*p)[2], (*p)[3]), a.distance);
    if (!c) return fail("option --points: " + c.error().message);
    calib = *c;
  } else {
    auto board = parseBoard(a.board, a.square);
    if (!board) return fail(board.error().message);
    std::vector<cv::Mat> images;
    for (const auto& path : a.boards) {
      cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
      if (image.empty())
        return fail(fmt::format("option --checkerboard: {}: not a readable image", path));
      images.push_back(std::move(image));
    }
    if (a.scale_only) {
      if (images.size() != 1)
        return fail("option --scale-only: expected one fronto-parallel board image");
      auto c = vi::scaleFromCheckerboard(images.front(), *board, a.boards.front());
      if (!c) return fail(c.error().message);
      calib = *c;
    } else {
      if (a.pose_image < 0 || static_cast<std::size_t>(a.pose_image) >= images.size())
        return fail(
            fmt::format("option --pose-image: value {}: expected 0..{} (an index into "
                        "--checkerboard)",
                        a.pose_image,
                        images.size() - 1));
      auto c = vi::calibrateCheckerboard(
          images, a.boards, *board, static_cast<std::size_t>(a.pose_image));
      if (!c) return fail(c.error().message);
      calib = *c;
    }
  }
  if (Status st = vi::writeCalibration(a.out, calib); !st)
    return fail(st.message(), kExitWriteFailed);
  if (calib.kind == vi::CalibrationKind::kScale) {
    std::printf("softshape track: %s: scale %.6g m/px (%.4g px/mm), origin (%.2f, %.2f) px\n",
                a.out.c_str(),
                calib.m_per_px,
                1e-3 / calib.m_per_px,
                calib.origin_px.x(),
                calib.origin_px.y());
  } else {
    const auto& in = calib.camera.intrinsics;
    std::printf(
        "softshape track: %s: camera from %d images, RMS reprojection %.3f px, f = (%.2f, %.2f) "
        "px, "
        "c = (%.2f, %.2f) px, camera %.4f m from the board origin\n",
        a.out.c_str(),
        calib.images,
        calib.rms_reprojection_px,
        in.fx_px,
        in.fy_px,
        in.cx_px,
        in.cy_px,
        calib.camera.center().norm());
  }
  return kExitOk;
}

int runCrop(const TrackArgs& a) {
  if (a.input.empty())
    return fail("--crop-template: a VIDEO (file or folder of PNG frames) is required");
  if (a.out.empty()) return fail("option --out: required: the template image (tip.png) to write");
  if (auto s = checkOutputFile("--out", a.out, a.force); !s) return fail(s.message());
  auto at = parseVector("--crop-template", a.crop, 2);
  if (!at) return fail(at.error().message);
  auto frame = vi::readFrame(a.input, a.frame);
  if (!frame) return fail(frame.error().message);
  auto marker = vi::cropTemplate(*frame, Eigen::Vector2d((*at)[0], (*at)[1]), a.template_size);
  if (!marker) return fail("option --crop-template: " + marker.error().message);
  if (auto t = vi::TipTracker::create(*marker, vi::TrackerOptions{}); !t)
    return fail("option --crop-template: " + t.error().message);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", *marker, png))
    return fail(a.out + ": PNG encoding failed", kExitWriteFailed);
  if (Status st = runlog::writeTextFile(
          a.out, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      !st)
    return fail(st.message(), kExitWriteFailed);
  std::printf("softshape track: %s: %dx%d px template from frame %d of %s at (%g, %g) px\n",
              a.out.c_str(),
              marker->cols,
              marker->rows,
              a.frame,
              a.input.c_str(),
              (*at)[0],
              (*at)[1]);
  return kExitOk;
}

int runTrack(const TrackArgs& a) {
  if (a.input.empty()) return fail("a VIDEO (file or folder of PNG frames) is required");
  if (a.marker.empty()) return fail("option --template: required: an image of the tip marker");
  if (a.out.empty()) return fail("option --out: required: the tip.csv to write");
  if (auto s = checkOutputFile("--out", a.out, a.force); !s) return fail(s.message());
  cv::Mat marker;
  try {
    marker = cv::imread(a.marker, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    marker.release();
  }
  if (marker.empty())
    return fail(
        fmt::format("option --template: {}: not a readable image (PNG, JPEG, …)", a.marker));
  vi::TrackerOptions options;
  options.min_confidence = a.min_confidence;
  options.search_margin_px = a.search_margin;
  options.max_jump_px = a.max_jump;
  if (!a.roi.empty()) {
    auto roi = parseRoi(a.roi);
    if (!roi) return fail(roi.error().message);
    options.roi = *roi;
  }
  std::optional<vi::Calibration> calib;
  if (!a.calib.empty()) {
    auto c = vi::readCalibration(a.calib);
    if (!c) return fail(c.error().message);
    calib = *c;
  }
  if (auto t = vi::TipTracker::create(marker, options); !t)
    return fail(fmt::format("option --template: {}: {}", a.marker, t.error().message));
  auto samples = vi::trackVideo(a.input, marker, options, a.fps);
  if (!samples) {
    const std::string& m = samples.error().message;
    return fail(m.rfind("ROI ", 0) == 0 ? "option --roi: " + m : m);
  }
  if (Status st = runlog::writeTextFile(a.out, vi::trackCsv(*samples, calib ? &*calib : nullptr));
      !st)
    return fail(st.message(), kExitWriteFailed);
  int tracked = 0;
  int lost = 0;
  int reacquired = 0;
  for (const auto& s : *samples) {
    if (s.status == vi::TrackStatus::kTracked) ++tracked;
    if (s.status == vi::TrackStatus::kLost) ++lost;
    if (s.status == vi::TrackStatus::kReacquired) ++reacquired;
  }
  std::printf("softshape track: %s: %zu frames, %d tracked, %d lost, %d reacquired%s\n",
              a.out.c_str(),
              samples->size(),
              tracked,
              lost,
              reacquired,
              calib ? "" : " (pixels only: give --calib for x, y, z)");
  return kExitOk;
}

int runCompare(const TrackArgs& a, const CLI::App& cmd) {
  if (a.input.empty()) return fail("--compare: the tracked tip CSV (tip.csv) is required");
  auto track = vi::readTrackCsv(a.input);
  if (!track) return fail(track.error().message);
  auto scene = vi::loadScene(a.compare, a.robot);
  if (!scene) return fail(scene.error().message);
  vi::CompareOptions options;
  options.max_offset_s = a.max_offset;
  if (cmd.count("--offset") > 0) {
    options.estimate_offset = false;
    options.fixed_offset_s = a.offset;
  }
  if (!a.calib.empty()) {
    auto c = vi::readCalibration(a.calib);
    if (!c) return fail(c.error().message);
    options.m_per_px = vi::metresPerPixel(*c);
  }
  auto r = vi::compareTrack(*track, *scene, options);
  if (!r) return fail(fmt::format("{} against {}: {}", a.input, a.compare, r.error().message));
  if (a.json) {
    nlohmann::json j;
    j["track"] = a.input;
    j["log"] = a.compare;
    j["robot"] = scene->model.name;
    j["frames"] = r->frames_used;
    j["offset_s"] = r->offset_s;
    j["offset_range_s"] = std::vector<double>{r->offset_range_s.x(), r->offset_range_s.y()};
    j["calibrated"] = r->calibrated;
    j["scale_px_per_m"] = r->calibrated ? nlohmann::json() : nlohmann::json(r->scale);
    j["m_per_px"] = r->m_per_px;
    const auto vec = [](const Vector3& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
    j["error"] = {{"mean_abs_m", vec(r->error.mean_abs)},
                  {"max_abs_m", vec(r->error.max_abs)},
                  {"mean_norm_m", r->error.mean_norm},
                  {"max_norm_m", r->error.max_norm},
                  {"rms_norm_m", r->error.rms_norm},
                  {"mean_norm_px", r->mean_px},
                  {"max_norm_px", r->max_px}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf(
      "softshape track: %s against %s (robot %s): %d frames, time offset %+.4f s%s\n",
      a.input.c_str(),
      a.compare.c_str(),
      scene->model.name.c_str(),
      r->frames_used,
      r->offset_s,
      options.estimate_offset ? " (estimated; log time = video time + offset)" : " (given)");
  if (options.estimate_offset) {
    const double width = r->offset_range_s.y() - r->offset_range_s.x();
    std::printf("  offsets fitting within 25 %% of the best: %+.4f .. %+.4f s%s\n",
                r->offset_range_s.x(),
                r->offset_range_s.y(),
                width > 0.1 ? " — poorly determined: start the video before a step, or calibrate "
                              "(docs/tracking.md)"
                            : "");
  }
  if (r->calibrated) {
    std::printf("  frame: track (calibrated, m) = R · robot + t, |t| = %.4f m\n",
                r->translation.norm());
  } else {
    std::printf("  frame: track (px) = s · R · robot + t, s = %.2f px/m (%.4g mm/px)\n",
                r->scale,
                1e3 / r->scale);
  }
  std::printf("  %-5s %11s %11s %11s %11s %11s\n",
              "error",
              "x [m]",
              "y [m]",
              "z [m]",
              "norm [m]",
              "norm [px]");
  const auto px = [](double v) {
    return std::isfinite(v) ? fmt::format("{:11.3f}", v) : "          -";
  };
  std::printf("  %-5s %11.3e %11.3e %11.3e %11.3e %s\n",
              "mean",
              r->error.mean_abs.x(),
              r->error.mean_abs.y(),
              r->error.mean_abs.z(),
              r->error.mean_norm,
              px(r->mean_px).c_str());
  std::printf("  %-5s %11.3e %11.3e %11.3e %11.3e %s\n",
              "max",
              r->error.max_abs.x(),
              r->error.max_abs.y(),
              r->error.max_abs.z(),
              r->error.max_norm,
              px(r->max_px).c_str());
  std::printf("  (per axis: |error| in the robot frame; norm [px] from %s)\n",
              r->calibrated
                  ? (options.m_per_px > 0.0 ? "the calibration's m/px" : "- (give --calib)")
                  : "the fitted scale");
  return kExitOk;
}

void addTrackCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TrackArgs>();
  auto* cmd = app.add_subcommand(
      "track",
      "Track the tip marker in camera video (template matching), calibrate, compare with a log");
  cmd->add_option(
      "input", args->input, "VIDEO (a file or a folder of PNG frames); with --compare: tip.csv");
  cmd->add_option("--template", args->marker, "image of the tip marker (its centre is the tip)");
  cmd->add_option("--roi", args->roi, "search region x,y,w,h [px]; default: the whole frame");
  cmd->add_option("--calib", args->calib, "calib.yaml: x, y, z [m] in tip.csv; m/px for --compare");
  cmd->add_option("--out", args->out, "tip.csv (tracking) or calib.yaml (--calibrate)");
  cmd->add_option(
         "--min-confidence", args->min_confidence, "correlation peak below which the tip is lost")
      ->check(numberIn(-1.0, 1.0, "", true));
  cmd->add_option("--search-margin",
                  args->search_margin,
                  "search window margin around the last position [px]")
      ->check(integerIn(1, 10000, "px"));
  cmd->add_option("--max-jump", args->max_jump, "largest frame-to-frame move still tracked [px]")
      ->check(numberIn(0.0, 1e5, "px", true));
  cmd->add_option("--fps", args->fps, "frame rate [Hz]; default: the video's (25 for PNG folders)")
      ->check(numberIn(0.0, 10000.0, "Hz", true));
  cmd->add_flag("--force", args->force, "replace an existing --out");
  cmd->add_flag(
      "--calibrate", args->calibrate, "write a calibration (calib.yaml) instead of tracking");
  cmd->add_option("--scale", args->scale, "--calibrate: the scale [m/px]")
      ->check(numberIn(0.0, 1.0, "m/px", true));
  cmd->add_option("--origin", args->origin, "--calibrate --scale: pixel u,v of the origin");
  cmd->add_option("--points", args->points, "--calibrate: two marked pixels u1,v1,u2,v2");
  cmd->add_option("--distance", args->distance, "--calibrate --points: their distance [m]")
      ->check(numberIn(0.0, 100.0, "m", true));
  cmd->add_option(
      "--checkerboard", args->boards, "--calibrate: board images (>= 3; one with --scale-only)");
  cmd->add_option("--board", args->board, "--checkerboard: inner corners CxR (one even, one odd)");
  cmd->add_option("--square", args->square, "--checkerboard: square side [m]")
      ->check(numberIn(0.0, 1.0, "m", true));
  cmd->add_flag(
      "--scale-only", args->scale_only, "--checkerboard: a scale from one fronto-parallel board");
  cmd->add_option("--pose-image",
                  args->pose_image,
                  "--checkerboard: index of the image whose board is the world frame");
  cmd->add_option(
      "--compare", args->compare, "run log to compare the tracked tip (input: tip.csv) with");
  cmd->add_option("--robot", args->robot, "--compare: robot; default: the log sidecar's");
  cmd->add_option("--max-offset", args->max_offset, "--compare: time offsets searched in ±this [s]")
      ->check(numberIn(0.0, 1e4, "s"));
  cmd->add_option(
      "--offset", args->offset, "--compare: a known time offset [s] (log = video + offset)");
  cmd->add_flag("--json", args->json, "--compare: the report as JSON");
  cmd->add_option("--crop-template",
                  args->crop,
                  "write --out tip.png: the marker cropped around pixel u,v of a frame");
  cmd->add_option("--template-size", args->template_size, "--crop-template: side [px], odd")
      ->check(integerIn(5, 255, "px"));
  cmd->add_option("--frame", args->frame, "--crop-template: the frame to crop from (default 0)")
      ->check(integerIn(0));
  cmd->callback([args, cmd, &exit_code]() {
    const int modes = (args->calibrate ? 1 : 0) + (!args->compare.empty() ? 1 : 0) +
                      (!args->crop.empty() ? 1 : 0);
    if (modes > 1) {
      exit_code = fail("--calibrate, --compare and --crop-template: give one mode");
    } else if (!args->crop.empty()) {
      exit_code = runCrop(*args);
    } else if (args->calibrate) {
      exit_code = runCalibrate(*args, *cmd);
    } else if (!args->compare.empty()) {
      exit_code = runCompare(*args, *cmd);
    } else {
      exit_code = runTrack(*args);
    }
  });
}

const SubcommandRegistrar kRegistrar{80, addTrackCommand};
}  // namespace

}  // namespace softshape::cli
