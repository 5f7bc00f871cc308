// Video output of the renderer: cv::VideoWriter, ffmpeg for GIF, PNG folders
// (softshape/vision/render.hpp "video output").
#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <utility>
#include <vector>

#include "softshape/core/assert.hpp"
#include "softshape/vision/render.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX, for posix_spawnp

namespace softshape::vision {

namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) {
    return static_cast<char>(std::tolower(c));
  });
  return ext;
}

/// A fresh temporary name next to `path`, keeping its extension (the writer picks its container
/// from it): "<folder>/.<name>.partial-<pid>.<ext>".
std::string temporaryNextTo(const std::string& path) {
  const fs::path p(path);
  const fs::path folder = p.has_parent_path() ? p.parent_path() : fs::path(".");
  return (folder /
          fmt::format(".{}.partial-{}{}", p.stem().string(), ::getpid(), p.extension().string()))
      .string();
}

Status runProgram(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));  // NOLINT
  args.push_back(nullptr);
  pid_t pid = 0;
  if (const int rc = posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), environ); rc != 0)
    return Error{fmt::format("cannot run {}: {}", argv[0], std::strerror(rc))};
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR)
      return Error{fmt::format("{}: waitpid failed: {}", argv[0], std::strerror(errno))};
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return Error{fmt::format(
        "{} failed (exit status {})", argv[0], WIFEXITED(status) ? WEXITSTATUS(status) : -1)};
  return {};
}

}  // namespace

std::string findFfmpeg() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  std::string_view rest(path);
  while (!rest.empty()) {
    const auto colon = rest.find(':');
    const std::string dir(rest.substr(0, colon));
    rest = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon + 1);
    if (dir.empty()) continue;
    const std::string candidate = dir + "/ffmpeg";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

Expected<VideoFormat> videoFormatOf(const std::string& path) {
  if (path.empty()) return Error{"an empty output path: expected a .mp4, .avi, .gif or a folder"};
  const std::string ext = lowerExtension(path);
  if (ext == ".mp4") return VideoFormat::kMp4;
  if (ext == ".avi") return VideoFormat::kAvi;
  if (ext == ".gif") return VideoFormat::kGif;
  std::error_code ec;
  if (path.back() == '/' || ext.empty() || fs::is_directory(path, ec)) return VideoFormat::kFrames;
  return Error{fmt::format(
      "{}: extension '{}': expected .mp4, .avi, .gif or a folder (frames/)", path, ext)};
}

struct VideoSink::Impl {
  VideoFormat format{VideoFormat::kFrames};
  std::string path;
  std::string temporary;  // the video file being written, or the GIF's PNG folder
  std::string ffmpeg;
  double fps{25.0};
  cv::Size size;
  cv::VideoWriter writer;
  int written{0};
  bool finished{false};

  void discard() {
    std::error_code ec;
    if (writer.isOpened()) writer.release();
    if (!temporary.empty()) fs::remove_all(temporary, ec);
    temporary.clear();
  }
};

VideoSink::VideoSink(Impl* impl) : impl_(impl) {}
VideoSink::VideoSink(VideoSink&& other) noexcept
    : impl_(std::exchange(other.impl_, nullptr)), frames_(other.frames_) {}
VideoSink& VideoSink::operator=(VideoSink&& other) noexcept {
  if (this != &other) {
    if (impl_ != nullptr) {
      impl_->discard();
      delete impl_;  // NOLINT(cppcoreguidelines-owning-memory)
    }
    impl_ = std::exchange(other.impl_, nullptr);
    frames_ = other.frames_;
  }
  return *this;
}
VideoSink::~VideoSink() {
  if (impl_ != nullptr) {
    if (!impl_->finished) impl_->discard();
    delete impl_;  // NOLINT(cppcoreguidelines-owning-memory)
  }
}

Expected<VideoSink> VideoSink::open(const std::string& path, double fps, cv::Size size) {
  auto format = videoFormatOf(path);
  if (!format) return format.error();
  if (!(fps > 0.0) || fps > 1000.0)
    return Error{fmt::format("frame rate {} Hz: expected a number in (0, 1000] Hz", fps)};
  auto impl = std::make_unique<Impl>();
  impl->format = *format;
  impl->path = path;
  impl->fps = fps;
  impl->size = size;
  std::error_code ec;
  const fs::path parent =
      fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  switch (*format) {
    case VideoFormat::kMp4:
    case VideoFormat::kAvi: {
      if (!fs::is_directory(parent, ec))
        return Error{fmt::format("{}: folder {} does not exist", path, parent.string())};
      impl->temporary = temporaryNextTo(path);
      const int fourcc = *format == VideoFormat::kMp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                                                      : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
      impl->writer.open(impl->temporary, cv::CAP_FFMPEG, fourcc, fps, size, true);
      if (!impl->writer.isOpened()) {
        impl->discard();
        return Error{fmt::format("{}: OpenCV cannot open a video writer ({}) for this file",
                                 path,
                                 *format == VideoFormat::kMp4 ? "mp4v" : "MJPG")};
      }
      break;
    }
    case VideoFormat::kGif: {
      impl->ffmpeg = findFfmpeg();
      if (impl->ffmpeg.empty())
        return Error{fmt::format(
            "{}: GIF output needs ffmpeg on PATH (Debian package ffmpeg); none found", path)};
      if (!fs::is_directory(parent, ec))
        return Error{fmt::format("{}: folder {} does not exist", path, parent.string())};
      impl->temporary = temporaryNextTo(path) + ".frames";
      if (!fs::create_directories(impl->temporary, ec) || ec)
        return Error{fmt::format("{}: cannot create {}: {}", path, impl->temporary, ec.message())};
      break;
    }
    case VideoFormat::kFrames: {
      fs::create_directories(path, ec);
      if (ec || !fs::is_directory(path))
        return Error{fmt::format(
            "{}: cannot create the frames folder: {}", path, ec ? ec.message() : "not a folder")};
      break;
    }
  }
  return VideoSink(impl.release());
}

Status VideoSink::write(const cv::Mat& frame) {
  SOFTSHAPE_DEMAND(impl_ != nullptr && !impl_->finished);
  if (frame.size() != impl_->size || frame.type() != CV_8UC3)
    return Error{fmt::format("{}: frame {} is {}x{}: expected {}x{} BGR",
                             impl_->path,
                             frames_,
                             frame.cols,
                             frame.rows,
                             impl_->size.width,
                             impl_->size.height)};
  switch (impl_->format) {
    case VideoFormat::kMp4:
    case VideoFormat::kAvi:
      impl_->writer.write(frame);
      break;
    case VideoFormat::kGif:
    case VideoFormat::kFrames: {
      const std::string folder =
          impl_->format == VideoFormat::kGif ? impl_->temporary : impl_->path;
      const std::string name =
          (fs::path(folder) / fmt::format("frame_{:05d}.png", frames_)).string();
      bool ok = false;
      try {
        ok = cv::imwrite(name, frame);
      } catch (const cv::Exception& e) {
        return Error{fmt::format("{}: {}", name, e.what())};
      }
      if (!ok) return Error{fmt::format("{}: cannot write the PNG frame", name)};
      break;
    }
  }
  ++frames_;
  return {};
}

Status VideoSink::finish() {
  SOFTSHAPE_DEMAND(impl_ != nullptr && !impl_->finished);
  Impl& d = *impl_;
  std::error_code ec;
  switch (d.format) {
    case VideoFormat::kMp4:
    case VideoFormat::kAvi:
      d.writer.release();
      fs::rename(d.temporary, d.path, ec);
      if (ec) {
        d.discard();
        return Error{fmt::format("{}: cannot rename the finished video: {}", d.path, ec.message())};
      }
      d.temporary.clear();
      break;
    case VideoFormat::kGif: {
      const std::string gif = temporaryNextTo(d.path);
      const Status st = runProgram({d.ffmpeg,
                                    "-nostdin",
                                    "-y",
                                    "-loglevel",
                                    "error",
                                    "-framerate",
                                    fmt::format("{}", d.fps),
                                    "-i",
                                    (fs::path(d.temporary) / "frame_%05d.png").string(),
                                    "-vf",
                                    "split[a][b];[a]palettegen[p];[b][p]paletteuse",
                                    "-loop",
                                    "0",
                                    gif});
      if (!st) {
        fs::remove(gif, ec);
        d.discard();
        return Error{fmt::format("{}: {}", d.path, st.message())};
      }
      fs::rename(gif, d.path, ec);
      if (ec) {
        fs::remove(gif, ec);
        d.discard();
        return Error{fmt::format("{}: cannot rename the finished GIF: {}", d.path, ec.message())};
      }
      d.discard();
      break;
    }
    case VideoFormat::kFrames:
      break;
  }
  d.finished = true;
  return {};
}

}  // namespace softshape::vision
