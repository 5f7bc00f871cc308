// Tracker calibration: scale or full camera, and calib.yaml (softshape/vision/calibration.hpp).
#include "softshape/vision/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "softshape/core/read_file.hpp"
#include "softshape/model/yaml_reader.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::vision {

namespace yr = yaml_reader;
using dims::kDimensionless;
using dims::kLength;

std::optional<Vector3> pixelToWorld(const Calibration& calibration, const Eigen::Vector2d& pixel) {
  if (calibration.kind == CalibrationKind::kScale) {
    const double s = calibration.m_per_px;
    return Vector3((pixel.x() - calibration.origin_px.x()) * s,
                   0.0,
                   -(pixel.y() - calibration.origin_px.y()) * s);
  }
  return intersectPlane(
      calibration.camera, pixel, calibration.plane_point, calibration.plane_normal);
}

double metresPerPixel(const Calibration& calibration) {
  if (calibration.kind == CalibrationKind::kScale) return calibration.m_per_px;
  const Camera& c = calibration.camera;
  // Depth of the plane point along the optical axis.
  const double depth = (c.R_cw * calibration.plane_point + c.t_cw).z();
  const double f = 0.5 * (c.intrinsics.fx_px + c.intrinsics.fy_px);
  return std::abs(depth) / f;
}

Expected<Calibration> scaleFromPoints(const Eigen::Vector2d& a,
                                      const Eigen::Vector2d& b,
                                      double distance_m) {
  if (!(distance_m > 0.0) || !std::isfinite(distance_m))
    return Error{fmt::format("distance {} m: expected a length > 0 m", distance_m)};
  const double px = (b - a).norm();
  if (!(px >= 1.0))
    return Error{
        fmt::format("points ({}, {}) and ({}, {}) are {:.3g} px apart: expected at least 1 px",
                    a.x(),
                    a.y(),
                    b.x(),
                    b.y(),
                    px)};
  Calibration c;
  c.kind = CalibrationKind::kScale;
  c.m_per_px = distance_m / px;
  c.origin_px = a;
  return c;
}

std::vector<cv::Point3f> Checkerboard::corners() const {
  std::vector<cv::Point3f> out;
  out.reserve(static_cast<std::size_t>(rows * columns));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      out.emplace_back(static_cast<float>(c * square_m), static_cast<float>(r * square_m), 0.0F);
  return out;
}

namespace {

cv::Mat toGray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

double sampleGray(const cv::Mat& gray, cv::Point2f p) {
  const int x = static_cast<int>(std::lround(p.x));
  const int y = static_cast<int>(std::lround(p.y));
  if (x < 0 || y < 0 || x >= gray.cols || y >= gray.rows) return -1.0;
  return gray.at<unsigned char>(y, x);
}

}  // namespace

Expected<std::vector<cv::Point2f>> findBoard(const cv::Mat& image,
                                             const Checkerboard& board,
                                             const std::string& name) {
  if (image.empty()) return Error{name + ": empty image"};
  const cv::Mat gray = toGray(image);
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.columns, board.rows);
  const bool found = cv::findChessboardCorners(
      gray, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found)
    return Error{fmt::format(
        "{}: no checkerboard of {}x{} inner corners found: expected the whole board in view",
        name,
        board.columns,
        board.rows)};
  cv::cornerSubPix(gray,
                   corners,
                   cv::Size(5, 5),
                   cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-4));
  // Put the corners in the board's order (docs/tracking.md "Calibration"): corner 0 first, x along
  // a row, y along a column, z = x × y into the board (away from the camera), so the image's
  // (row step × column step) is positive; the square diagonally outside corner 0 is dark.
  const auto step = [&](std::size_t from, std::size_t to) { return corners[to] - corners[from]; };
  const auto cols = static_cast<std::size_t>(board.columns);
  const auto rows = static_cast<std::size_t>(board.rows);
  const cv::Point2f row0 = step(0, 1);
  const cv::Point2f col0 = step(0, cols);
  if (row0.x * col0.y - row0.y * col0.x < 0.0F) {
    // Mirrored: reverse the order of the rows.
    std::vector<cv::Point2f> flipped;
    flipped.reserve(corners.size());
    for (std::size_t r = rows; r-- > 0;)
      for (std::size_t c = 0; c < cols; ++c) flipped.push_back(corners[r * cols + c]);
    corners = std::move(flipped);
  }
  const cv::Point2f c0 = corners.front();
  const cv::Point2f along_row = step(0, 1);
  const cv::Point2f along_col = step(0, cols);
  const double outside = sampleGray(gray, c0 - 0.5F * along_row - 0.5F * along_col);
  const double inside = sampleGray(gray, c0 + 0.5F * along_row + 0.5F * along_col);
  if (outside >= 0.0 && inside >= 0.0 && outside > inside)
    std::reverse(corners.begin(), corners.end());  // turned by 180°
  return corners;
}

Expected<Calibration> scaleFromCheckerboard(const cv::Mat& image,
                                            const Checkerboard& board,
                                            const std::string& name) {
  auto corners = findBoard(image, board, name);
  if (!corners) return corners.error();
  double sum = 0.0;
  int count = 0;
  const auto at = [&](int r, int c) {
    return (*corners)[static_cast<std::size_t>(r * board.columns + c)];
  };
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.columns; ++c) {
      if (c + 1 < board.columns) {
        sum += cv::norm(at(r, c + 1) - at(r, c));
        ++count;
      }
      if (r + 1 < board.rows) {
        sum += cv::norm(at(r + 1, c) - at(r, c));
        ++count;
      }
    }
  Calibration c;
  c.kind = CalibrationKind::kScale;
  c.m_per_px = board.square_m / (sum / count);
  c.origin_px = Eigen::Vector2d(at(0, 0).x, at(0, 0).y);
  c.images = 1;
  return c;
}

Expected<Calibration> calibrateCheckerboard(const std::vector<cv::Mat>& images,
                                            const std::vector<std::string>& names,
                                            const Checkerboard& board,
                                            std::size_t pose_index) {
  if (images.size() < 3)
    return Error{fmt::format("{} checkerboard image{}: expected at least 3 poses of the board",
                             images.size(),
                             images.size() == 1 ? "" : "s")};
  if (pose_index >= images.size())
    return Error{fmt::format("pose image {}: expected 0..{}", pose_index, images.size() - 1)};
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::vector<cv::Point3f>> object_points;
  const cv::Size size = images.front().size();
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string& name = i < names.size() ? names[i] : fmt::format("image {}", i);
    if (images[i].size() != size)
      return Error{fmt::format("{}: {}x{} px: expected the size of the first image, {}x{} px",
                               name,
                               images[i].cols,
                               images[i].rows,
                               size.width,
                               size.height)};
    auto corners = findBoard(images[i], board, name);
    if (!corners) return corners.error();
    image_points.push_back(std::move(*corners));
    object_points.push_back(board.corners());
  }
  cv::Mat K;
  cv::Mat dist;
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  const double rms = cv::calibrateCamera(object_points,
                                         image_points,
                                         size,
                                         K,
                                         dist,
                                         rvecs,
                                         tvecs,
                                         cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST);
  cv::Mat rvec;
  cv::Mat tvec;
  if (!cv::solvePnP(object_points[pose_index], image_points[pose_index], K, dist, rvec, tvec))
    return Error{fmt::format("{}: solvePnP found no pose of the board",
                             pose_index < names.size() ? names[pose_index] : "pose image")};
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Calibration c;
  c.kind = CalibrationKind::kCamera;
  Intrinsics& in = c.camera.intrinsics;
  in.width_px = size.width;
  in.height_px = size.height;
  in.fx_px = K.at<double>(0, 0);
  in.fy_px = K.at<double>(1, 1);
  in.cx_px = K.at<double>(0, 2);
  in.cy_px = K.at<double>(1, 2);
  for (int k = 0; k < 5 && k < static_cast<int>(dist.total()); ++k)
    in.distortion[static_cast<std::size_t>(k)] = dist.at<double>(k);
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) c.camera.R_cw(r, col) = R.at<double>(r, col);
    c.camera.t_cw[r] = tvec.at<double>(r);
  }
  c.plane_point = Vector3::Zero();
  c.plane_normal = Vector3::UnitZ();
  c.rms_reprojection_px = rms;
  c.images = static_cast<int>(images.size());
  return c;
}

// ---- calib.yaml ----------------------------------------------------------------------------

std::string calibrationYaml(const Calibration& c) {
  std::string out =
      "# softshape tip-tracker calibration (docs/tracking.md \"calib.yaml\")\n"
      "format: softshape-calibration\n";
  if (c.kind == CalibrationKind::kScale) {
    out += "kind: scale\n";
    out +=
        fmt::format("m_per_px: {:.17g}        # metres per pixel in the tip's plane\n", c.m_per_px);
    out += fmt::format(
        "origin_px: [{:.17g}, {:.17g}]  # pixel of x = z = 0\n", c.origin_px.x(), c.origin_px.y());
    if (c.images > 0) out += fmt::format("images: {}\n", c.images);
    return out;
  }
  const Camera& cam = c.camera;
  const Intrinsics& in = cam.intrinsics;
  out += "kind: camera\n";
  out += fmt::format("image_size_px: [{}, {}]\n", in.width_px, in.height_px);
  out += fmt::format("focal_px: [{:.17g}, {:.17g}]\n", in.fx_px, in.fy_px);
  out += fmt::format("center_px: [{:.17g}, {:.17g}]\n", in.cx_px, in.cy_px);
  out +=
      fmt::format("distortion: [{:.17g}, {:.17g}, {:.17g}, {:.17g}, {:.17g}]  # k1 k2 p1 p2 k3\n",
                  in.distortion[0],
                  in.distortion[1],
                  in.distortion[2],
                  in.distortion[3],
                  in.distortion[4]);
  out += "# world -> camera: p_camera = rotation * p_world + translation\n";
  out += "rotation:\n";
  for (int r = 0; r < 3; ++r)
    out += fmt::format(
        "  - [{:.17g}, {:.17g}, {:.17g}]\n", cam.R_cw(r, 0), cam.R_cw(r, 1), cam.R_cw(r, 2));
  out += fmt::format(
      "translation: [{:.17g} m, {:.17g} m, {:.17g} m]\n", cam.t_cw.x(), cam.t_cw.y(), cam.t_cw.z());
  out += "# the plane the tip moves in (world frame)\n";
  out += fmt::format("plane_point: [{:.17g} m, {:.17g} m, {:.17g} m]\n",
                     c.plane_point.x(),
                     c.plane_point.y(),
                     c.plane_point.z());
  out += fmt::format("plane_normal: [{:.17g}, {:.17g}, {:.17g}]\n",
                     c.plane_normal.x(),
                     c.plane_normal.y(),
                     c.plane_normal.z());
  if (c.images > 0) {
    out += fmt::format("rms_reprojection_px: {:.6g}\n", c.rms_reprojection_px);
    out += fmt::format("images: {}\n", c.images);
  }
  return out;
}

Status writeCalibration(const std::string& path, const Calibration& calibration) {
  return runlog::writeTextFile(path, calibrationYaml(calibration));
}

namespace {

/// A list of `n` quantities of `dimension` at `key` (nullopt after reporting).
std::optional<std::vector<double>> list(yr::Reader& reader,
                                        const yr::MapView& map,
                                        std::string_view key,
                                        std::size_t n,
                                        Dimension dimension,
                                        yr::Bound bound,
                                        bool required,
                                        const std::string& expectation) {
  const yr::Entry* e = map.lookup(key, required, expectation);
  if (e == nullptr) return std::nullopt;
  if (!e->value.IsSequence() || e->value.size() != n) {
    reader.failValue(e->value, map.childPath(key), expectation);
    return std::nullopt;
  }
  std::vector<double> out;
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) {
    auto v = yr::quantityNode(
        reader, e->value[i], fmt::format("{}[{}]", map.childPath(key), i), dimension, bound);
    if (v) {
      out.push_back(*v);
    } else {
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return out;
}

}  // namespace

Expected<Calibration> parseCalibration(const std::string& text, const std::string& source) {
  yr::Reader reader(source, yr::kConfigFileStyle);
  auto doc = yr::load(reader, text);
  if (!doc) return reader.error();
  const yr::MapView map(reader,
                        *doc,
                        "",
                        {"format",
                         "kind",
                         "m_per_px",
                         "origin_px",
                         "image_size_px",
                         "focal_px",
                         "center_px",
                         "distortion",
                         "rotation",
                         "translation",
                         "plane_point",
                         "plane_normal",
                         "rms_reprojection_px",
                         "images"});
  if (!map.valid()) return reader.error();
  Calibration c;
  if (const yr::Entry* e = map.lookup("format", false, "softshape-calibration"); e != nullptr) {
    if (!e->value.IsScalar() || e->value.Scalar() != "softshape-calibration")
      reader.failValue(e->value, "format", "softshape-calibration");
  }
  const auto kind = yr::text(reader, map, "kind", true);
  if (kind && *kind != "scale" && *kind != "camera")
    reader.failValue(map.find("kind")->value, "kind", "scale or camera");
  if (const auto images = yr::integer(reader, map, "images", 0, 100000, false)) {
    c.images = static_cast<int>(*images);
  }
  const auto refuse = [&](std::initializer_list<std::string_view> keys, std::string_view other) {
    for (const std::string_view key : keys)
      if (const yr::Entry* e = map.find(key); e != nullptr)
        reader.fail(e->key_node.Mark(),
                    key,
                    fmt::format("a key of kind {}", other),
                    fmt::format("only the keys of kind {}", *kind));
  };
  if (kind && *kind == "scale") {
    c.kind = CalibrationKind::kScale;
    if (auto s = yr::quantity(reader, map, "m_per_px", kDimensionless, yr::Bound::kPositive))
      c.m_per_px = *s;
    if (auto o = list(reader,
                      map,
                      "origin_px",
                      2,
                      kDimensionless,
                      yr::Bound::kAny,
                      false,
                      "two numbers [u, v] (pixels)"))
      c.origin_px = Eigen::Vector2d((*o)[0], (*o)[1]);
    refuse({"image_size_px",
            "focal_px",
            "center_px",
            "distortion",
            "rotation",
            "translation",
            "plane_point",
            "plane_normal",
            "rms_reprojection_px"},
           "camera");
  } else if (kind && *kind == "camera") {
    c.kind = CalibrationKind::kCamera;
    Intrinsics& in = c.camera.intrinsics;
    if (auto s = list(reader,
                      map,
                      "image_size_px",
                      2,
                      kDimensionless,
                      yr::Bound::kPositive,
                      true,
                      "two positive integers [width, height] (pixels)")) {
      const bool integral = std::floor((*s)[0]) == (*s)[0] && std::floor((*s)[1]) == (*s)[1];
      if (!integral || (*s)[0] > 100000 || (*s)[1] > 100000) {
        reader.failValue(map.find("image_size_px")->value,
                         "image_size_px",
                         "two positive integers [width, height] (pixels)");
      } else {
        in.width_px = static_cast<int>((*s)[0]);
        in.height_px = static_cast<int>((*s)[1]);
      }
    }
    if (auto f = list(reader,
                      map,
                      "focal_px",
                      2,
                      kDimensionless,
                      yr::Bound::kPositive,
                      true,
                      "two numbers > 0 [fx, fy] (pixels)")) {
      in.fx_px = (*f)[0];
      in.fy_px = (*f)[1];
    }
    if (auto p = list(reader,
                      map,
                      "center_px",
                      2,
                      kDimensionless,
                      yr::Bound::kAny,
                      true,
                      "two numbers [cx, cy] (pixels)")) {
      in.cx_px = (*p)[0];
      in.cy_px = (*p)[1];
    }
    if (auto d = list(reader,
                      map,
                      "distortion",
                      5,
                      kDimensionless,
                      yr::Bound::kAny,
                      false,
                      "five numbers [k1, k2, p1, p2, k3]"))
      for (std::size_t k = 0; k < 5; ++k) in.distortion[k] = (*d)[k];
    if (const yr::Entry* e = map.lookup("rotation", true, "a 3x3 rotation matrix (three rows)")) {
      bool ok = e->value.IsSequence() && e->value.size() == 3;
      for (std::size_t r = 0; ok && r < 3; ++r) {
        const YAML::Node row = e->value[r];
        if (!row.IsSequence() || row.size() != 3) {
          reader.failValue(row, fmt::format("rotation[{}]", r), "a row of three numbers");
          ok = false;
          break;
        }
        for (std::size_t col = 0; col < 3; ++col) {
          auto v = yr::quantityNode(reader,
                                    row[col],
                                    fmt::format("rotation[{}][{}]", r, col),
                                    kDimensionless,
                                    yr::Bound::kAny);
          if (!v) {
            ok = false;
          } else {
            c.camera.R_cw(static_cast<Index>(r), static_cast<Index>(col)) = *v;
          }
        }
      }
      if (!e->value.IsSequence() || e->value.size() != 3) {
        reader.failValue(e->value, "rotation", "a 3x3 rotation matrix (three rows)");
      } else if (ok) {
        const Matrix3& R = c.camera.R_cw;
        const double orth = (R.transpose() * R - Matrix3::Identity()).norm();
        if (orth > 1e-6 || R.determinant() < 0.0)
          reader.failValue(
              e->value,
              "rotation",
              fmt::format("a rotation matrix (R^T R = I to 1e-6, det +1; got |R^T R - I| = {:.3g}, "
                          "det {:.6g})",
                          orth,
                          R.determinant()));
      }
    }
    if (auto t = list(reader,
                      map,
                      "translation",
                      3,
                      kLength,
                      yr::Bound::kAny,
                      true,
                      "three lengths [x m, y m, z m]"))
      c.camera.t_cw = Vector3((*t)[0], (*t)[1], (*t)[2]);
    if (auto p = list(reader,
                      map,
                      "plane_point",
                      3,
                      kLength,
                      yr::Bound::kAny,
                      false,
                      "three lengths [x m, y m, z m]"))
      c.plane_point = Vector3((*p)[0], (*p)[1], (*p)[2]);
    if (auto n = list(reader,
                      map,
                      "plane_normal",
                      3,
                      kDimensionless,
                      yr::Bound::kAny,
                      false,
                      "three numbers, not all 0")) {
      const Vector3 normal((*n)[0], (*n)[1], (*n)[2]);
      if (normal.norm() < 1e-12) {
        reader.failValue(
            map.find("plane_normal")->value, "plane_normal", "three numbers, not all 0");
      } else {
        c.plane_normal = normal.normalized();
      }
    }
    if (auto rms = yr::quantity(
            reader, map, "rms_reprojection_px", kDimensionless, yr::Bound::kNonNegative, false))
      c.rms_reprojection_px = *rms;
    refuse({"m_per_px", "origin_px"}, "scale");
  }
  if (!reader.ok()) return reader.error();
  return c;
}

Expected<Calibration> readCalibration(const std::string& path) {
  auto text = readFileBounded(path, kMaxYamlFileBytes, "calibration file");
  if (!text) return text.error();
  return parseCalibration(*text, path);
}

}  // namespace softshape::vision
