// `softshape render LOG --out shape.mp4|shape.gif|frames/`: an animation of a run log (robot from
// its sidecar): backbone, tendons, platforms, tip marker, the reference shape as a ghost and the
// time series beside it (docs/visualisation.md). Built with the vision module (OpenCV);
// without it, `render` and `track` say so.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <numbers>
#include <string>

#include "cli_common.hpp"
#include "commands.hpp"

#ifdef SOFTSHAPE_HAVE_VISION
#include "softshape/vision/calibration.hpp"
#include "softshape/vision/render.hpp"
#endif

namespace softshape::cli {
namespace {

#ifdef SOFTSHAPE_HAVE_VISION

namespace vi = vision;

struct RenderArgs {
  std::string log;
  std::string out;
  std::string robot;
  double azimuth_deg{-60.0};
  double elevation_deg{15.0};
  double distance_m{0.0};
  std::string camera;
  double fps{25.0};
  std::string size{"640x360"};
  double start{std::nan("")};
  double end{std::nan("")};
  bool no_panel{false};
  bool force{false};
};

int fail(const std::string& message, int code = kExitUsage) {
  std::fprintf(stderr, "softshape render: %s\n", message.c_str());
  return code;
}

/// "WxH" with both in 64..4096.
Expected<cv::Size> parseSize(const std::string& text) {
  const auto x = text.find('x');
  const auto bad = [&]() {
    return Error{
        fmt::format("option --size: value '{}': expected WxH in pixels, each 64..4096 "
                    "(e.g. 640x360)",
                    text)};
  };
  if (x == std::string::npos) return bad();
  const auto w = parseDecimal(text.substr(0, x));
  const auto h = parseDecimal(text.substr(x + 1));
  if (!w || !h || *w != std::floor(*w) || *h != std::floor(*h) || *w < 64 || *h < 64 || *w > 4096 ||
      *h > 4096)
    return bad();
  return cv::Size(static_cast<int>(*w), static_cast<int>(*h));
}

int runRender(const RenderArgs& a, const CLI::App& cmd) {
  namespace fs = std::filesystem;
  auto format = vi::videoFormatOf(a.out);
  if (!format) return fail("option --out: " + format.error().message);
  std::error_code ec;
  if (*format == vi::VideoFormat::kFrames) {
    if (fs::exists(a.out, ec) && !fs::is_directory(a.out, ec))
      return fail(fmt::format("option --out: {}: exists and is not a folder", a.out));
    if (fs::is_directory(a.out, ec) && !fs::is_empty(a.out, ec) && !a.force)
      return fail(fmt::format(
          "option --out: {}: a folder that is not empty; give --force to write frames into it",
          a.out));
  } else if (auto s = checkOutputFile("--out", a.out, a.force); !s) {
    return fail(s.message());
  }
  if (*format == vi::VideoFormat::kGif && vi::findFfmpeg().empty())
    return fail(fmt::format(
        "option --out: {}: GIF output needs ffmpeg on PATH (Debian package ffmpeg); none found",
        a.out));
  const bool given_camera = !a.camera.empty();
  if (given_camera)
    for (const char* flag : {"--azimuth", "--elevation", "--distance", "--size"})
      if (cmd.count(flag) > 0)
        return fail(fmt::format(
            "option {}: the camera file {} sets the view: give one or the other", flag, a.camera));

  auto scene = vi::loadScene(a.log, a.robot);
  if (!scene) return fail(scene.error().message);
  const double t_first = scene->times.front();
  const double t_last = scene->times.back();
  const double start = std::isnan(a.start) ? t_first : a.start;
  const double end = std::isnan(a.end) ? t_last : a.end;
  if (start < t_first || start > t_last)
    return fail(fmt::format("option --start: value {} s: expected a time in the log's {} .. {} s",
                            start,
                            t_first,
                            t_last));
  if (end < start || end > t_last)
    return fail(fmt::format(
        "option --end: value {} s: expected a time in {} .. {} s (from --start to the log's end)",
        end,
        start,
        t_last));

  vi::Camera camera;
  int panel = 0;
  if (given_camera) {
    auto calib = vi::readCalibration(a.camera);
    if (!calib) return fail(calib.error().message);
    if (calib->kind != vi::CalibrationKind::kCamera)
      return fail(
          fmt::format("option --camera: {}: kind scale: expected a camera calibration "
                      "(kind: camera, docs/tracking.md)",
                      a.camera));
    camera = calib->camera;
    if (!a.no_panel) panel = std::max(160, camera.intrinsics.width_px * 2 / 3);
  } else {
    auto size = parseSize(a.size);
    if (!size) return fail(size.error().message);
    panel = a.no_panel ? 0 : size->width * 2 / 5;
    const double deg = std::numbers::pi / 180.0;
    camera = vi::framingCamera(scene->model,
                               size->width - panel,
                               size->height,
                               a.azimuth_deg * deg,
                               a.elevation_deg * deg,
                               a.distance_m);
  }
  vi::RenderOptions options;
  options.panel_width_px = panel;
  options.t_start = start;
  options.t_end = end;
  const cv::Size frame_size(camera.intrinsics.width_px + panel, camera.intrinsics.height_px);
  auto sink = vi::VideoSink::open(a.out, a.fps, frame_size);
  if (!sink) return fail("option --out: " + sink.error().message);
  const auto frames = static_cast<long>(std::floor((end - start) * a.fps + 1e-9)) + 1;
  for (long k = 0; k < frames; ++k) {
    const double t = start + static_cast<double>(k) / a.fps;
    if (Status st = sink->write(vi::renderFrame(*scene, camera, t, options)); !st)
      return fail(st.message(), kExitWriteFailed);
  }
  if (Status st = sink->finish(); !st) return fail(st.message(), kExitWriteFailed);
  std::printf("softshape render: %s: %ld frames of %dx%d px at %g Hz, %.3f .. %.3f s of %s\n",
              a.out.c_str(),
              frames,
              frame_size.width,
              frame_size.height,
              a.fps,
              start,
              end,
              a.log.c_str());
  return kExitOk;
}

void addRenderCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand(
      "render",
      "Animate a run log: robot shape, reference ghost and time series (.mp4, .gif, PNGs)");
  cmd->add_option("log", args->log, "run log (CSV; robot from its <log>.json sidecar)")->required();
  cmd->add_option("--out", args->out, "output: shape.mp4, shape.avi, shape.gif or a folder frames/")
      ->required();
  cmd->add_option("--robot", args->robot, "built-in robot or robot file; default: the sidecar's");
  cmd->add_option("--azimuth", args->azimuth_deg, "orbit camera azimuth about world +z [deg]")
      ->check(numberIn(-360.0, 360.0, "deg"));
  cmd->add_option("--elevation", args->elevation_deg, "orbit camera elevation [deg]")
      ->check(numberIn(-89.0, 89.0, "deg"));
  cmd->add_option("--distance", args->distance_m, "orbit camera distance [m]; default: framing")
      ->check(numberIn(0.0, 100.0, "m", true));
  cmd->add_option("--camera", args->camera, "camera file (calib.yaml of kind camera)");
  cmd->add_option("--fps", args->fps, "frames per second [Hz]")
      ->check(numberIn(0.0, 240.0, "Hz", true));
  cmd->add_option("--size", args->size, "output size WxH [px] (view and panel); default 640x360");
  cmd->add_option("--start", args->start, "first frame's log time [s]; default: the log's first");
  cmd->add_option("--end", args->end, "last frame's log time [s]; default: the log's last");
  cmd->add_flag("--no-panel", args->no_panel, "the 3-D view only, no time-series panel");
  cmd->add_flag("--force", args->force, "replace an existing output");
  cmd->callback([args, cmd, &exit_code]() { exit_code = runRender(*args, *cmd); });
}

const SubcommandRegistrar kRegistrar{85, addRenderCommand};

#else  // built without OpenCV: the commands exist and say so

void addUnavailable(CLI::App& app, int& exit_code, const char* name, const char* what) {
  auto* cmd = app.add_subcommand(name, what);
  cmd->allow_extras();
  cmd->callback([&exit_code, name]() {
    std::fprintf(stderr,
                 "softshape %s: this softshape was built without OpenCV (Debian libopencv-dev); "
                 "rebuild with it to %s\n",
                 name,
                 std::string(name) == "render" ? "render runs" : "track the tip in video");
    exit_code = kExitUsage;
  });
}

const SubcommandRegistrar kRender{
    85, [](CLI::App& app, int& exit_code) {
      addUnavailable(app, exit_code, "render", "Animate a run log (needs OpenCV: not built)");
    }};
const SubcommandRegistrar kTrack{
    80, [](CLI::App& app, int& exit_code) {
      addUnavailable(app, exit_code, "track", "Track the tip in video (needs OpenCV: not built)");
    }};

#endif

}  // namespace
}  // namespace softshape::cli
