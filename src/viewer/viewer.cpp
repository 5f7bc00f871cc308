// The viewer page writer (include/softshape/viewer/viewer.hpp, docs/visualisation.md).
#include "softshape/viewer/viewer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <utility>

#include "softshape/core/read_file.hpp"
#include "softshape/kinematics/kinematics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"

#ifndef SOFTSHAPE_THREE_JS
#define SOFTSHAPE_THREE_JS ""
#endif
#ifndef SOFTSHAPE_ORBIT_CONTROLS_JS
#define SOFTSHAPE_ORBIT_CONTROLS_JS ""
#endif
#ifndef SOFTSHAPE_WEB_DIR_DEFAULT
#define SOFTSHAPE_WEB_DIR_DEFAULT ""
#endif

namespace softshape::viewer {
namespace {

namespace fs = std::filesystem;

/// Largest template file (HTML, JS, CSS) and largest three.js file read: 16 MiB.
constexpr std::uint64_t kMaxTemplateBytes = std::uint64_t{1} << 24;
/// Largest summary.json read: 64 MiB.
constexpr std::uint64_t kMaxSummaryBytes = std::uint64_t{1} << 26;
/// Values (q, reference [rad|m], times [s]) are rounded to this step.
constexpr double kValueStep = 1e-6;

double roundValue(double v) {
  return std::round(v / kValueStep) * kValueStep;
}

std::int64_t micro(double v) {
  return static_cast<std::int64_t>(std::llround(v * 1e6));
}

bool hasTemplate(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "viewer.html", ec);
}

/// Bounding box of the drawn points [m].
struct Bounds {
  Vector3 lo{Vector3::Constant(std::numeric_limits<double>::infinity())};
  Vector3 hi{Vector3::Constant(-std::numeric_limits<double>::infinity())};
  void add(const Vector3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  [[nodiscard]] bool empty() const { return !(lo.array() <= hi.array()).all(); }
};

/// The backbone (and, when `tendons` is given, the tendon polylines and tip normals) of q, in µm.
void appendShape(const Model& model,
                 Data& data,
                 const VectorX& q,
                 int n,
                 nlohmann::json& backbone,
                 nlohmann::json* tendons,
                 nlohmann::json* normals,
                 Bounds& bounds) {
  forwardKinematics(model, data, q);
  // Frames at σ = k/n of every segment, base to tip (σ = 0 of the first segment only).
  std::vector<Isometry3> frames;
  std::vector<int> frame_segment;
  frames.reserve(static_cast<std::size_t>(model.num_segments * n + 1));
  for (int i = 0; i < model.num_segments; ++i) {
    for (int k = i == 0 ? 0 : 1; k <= n; ++k) {
      frames.push_back(framePose(model, data, q, i, static_cast<double>(k) / n));
      frame_segment.push_back(i);
    }
  }
  for (const auto& f : frames) {
    const Vector3 p = f.translation();
    bounds.add(p);
    for (int a = 0; a < 3; ++a) backbone.push_back(micro(p[a]));
  }
  if (tendons != nullptr) {
    for (const auto& tendon : model.tendons) {
      nlohmann::json line = nlohmann::json::array();
      const Vector3 offset(tendon.offset.x(), tendon.offset.y(), 0.0);
      for (std::size_t j = 0; j < frames.size(); ++j) {
        if (frame_segment[j] > tendon.segment) break;
        const Vector3 p = frames[j] * offset;
        bounds.add(p);
        for (int a = 0; a < 3; ++a) line.push_back(micro(p[a]));
      }
      tendons->push_back(std::move(line));
    }
  }
  if (normals != nullptr) {
    for (int i = 0; i < model.num_segments; ++i) {
      const Vector3 z = frames[static_cast<std::size_t>((i + 1) * n)].linear().col(2);
      for (int a = 0; a < 3; ++a) normals->push_back(micro(z[a]));
    }
  }
}

nlohmann::json boundsJson(const Bounds& b) {
  if (b.empty()) return nullptr;
  return {{"min", {b.lo.x(), b.lo.y(), b.lo.z()}}, {"max", {b.hi.x(), b.hi.y(), b.hi.z()}}};
}

/// The default orthographic view: centre of the box and 1.2 × its largest side (≥ 5 cm) [m].
nlohmann::json viewJson(const Bounds& b) {
  if (b.empty()) return {{"center", {0.0, 0.0, 0.0}}, {"span", 0.1}};
  const Vector3 c = 0.5 * (b.lo + b.hi);
  const double side = (b.hi - b.lo).maxCoeff();
  const auto r = [](double v) { return std::round(v * 1e4) / 1e4; };
  return {{"center", {r(c.x()), r(c.y()), r(c.z())}}, {"span", r(std::max(1.2 * side, 0.05))}};
}

Bounds boundsOf(const nlohmann::json& bounds) {
  Bounds b;
  if (bounds.is_object()) {
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = bounds["min"][static_cast<std::size_t>(a)].get<double>();
      b.hi[a] = bounds["max"][static_cast<std::size_t>(a)].get<double>();
    }
  }
  return b;
}

/// `text` with every "</script" written "<\/script" (the same JavaScript, but it cannot end the
/// inline script element).
std::string inlineScript(std::string text) {
  for (std::size_t at = 0; (at = text.find("</", at)) != std::string::npos; at += 3) {
    if (text.compare(at + 2, 6, "script") == 0 || text.compare(at + 2, 6, "SCRIPT") == 0)
      text.insert(at + 1, "\\");
  }
  return text;
}

std::string jsonForScript(const nlohmann::json& scene) {
  const std::string raw = scene.dump();
  std::string out;
  out.reserve(raw.size() + raw.size() / 64);
  for (const char c : raw) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

/// Subtracts from every integer of `frames[f]` the same integer of `frames[f - 1]` (nested
/// arrays of equal shapes), last frame first.
void subtractPrevious(nlohmann::json& frames) {
  const auto diff = [](nlohmann::json& cur, const nlohmann::json& prev, auto& self) -> void {
    for (std::size_t i = 0; i < cur.size() && i < prev.size(); ++i) {
      if (cur[i].is_array()) {
        self(cur[i], prev[i], self);
      } else {
        cur[i] = cur[i].get<std::int64_t>() - prev[i].get<std::int64_t>();
      }
    }
  };
  for (std::size_t f = frames.size(); f-- > 1;) diff(frames[f], frames[f - 1], diff);
}

/// The page's form of the scene: backbone, tendons and normals of every frame after the first as
/// differences from the previous frame ("frames_encoding": "delta"), about half the size.
nlohmann::json deltaEncoded(nlohmann::json scene) {
  for (auto& c : scene["cases"])
    for (const char* key : {"backbone", "tendons", "normals"})
      if (c.contains(key)) subtractPrevious(c[key]);
  scene["frames_encoding"] = "delta";
  return scene;
}

Expected<PageInfo> writePage(const nlohmann::json& scene, const std::string& out_path) {
  auto web = findWebDir();
  if (!web) return web.error();
  auto page = renderPage(deltaEncoded(scene), *web);
  if (!page) return page.error();
  if (Status s = runlog::writeTextFile(out_path, *page); !s) return Error{s.message()};
  PageInfo info;
  info.path = out_path;
  info.bytes = page->size();
  for (const auto& c : scene["cases"]) {
    ++info.cases;
    if (c.contains("t")) info.frames += static_cast<int>(c["t"].size());
  }
  return info;
}

std::string stringOr(const nlohmann::json& object, const char* key, const std::string& fallback) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : fallback;
}

}  // namespace

std::string threeJsPath() {
  return SOFTSHAPE_THREE_JS;
}

std::string orbitControlsPath() {
  return SOFTSHAPE_ORBIT_CONTROLS_JS;
}

Status checkAvailable() {
  if (threeJsPath().empty() || orbitControlsPath().empty())
    return Error{
        "the viewer needs three.js: this softshape was built without it (install Debian's "
        "libjs-three, scripts/setup.sh does, and re-run cmake)"};
  for (const std::string& path : {threeJsPath(), orbitControlsPath()}) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      return Error{fmt::format(
          "the viewer needs three.js: {} is missing (install Debian's libjs-three)", path)};
  }
  return {};
}

Expected<std::string> findWebDir() {
  if (const char* env = std::getenv("SOFTSHAPE_WEB_DIR"); env != nullptr && *env != '\0') {
    if (!hasTemplate(env))
      return Error{fmt::format("SOFTSHAPE_WEB_DIR={}: no viewer.html in that folder", env)};
    return std::string(env);
  }
  std::error_code ec;
  // The source tree above a build tree's executable, or <prefix>/share/softshape/web.
  fs::path dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  for (int up = 0; up < 6 && !ec && !dir.empty(); ++up, dir = dir.parent_path()) {
    if (hasTemplate(dir / "share" / "softshape" / "web"))
      return (dir / "share" / "softshape" / "web").string();
    if (hasTemplate(dir / "web")) return (dir / "web").string();
    if (dir == dir.parent_path()) break;
  }
  if (const char* data = std::getenv("SOFTSHAPE_DATA_DIR"); data != nullptr && *data != '\0')
    if (hasTemplate(fs::path(data) / "web")) return (fs::path(data) / "web").string();
  const std::string built = SOFTSHAPE_WEB_DIR_DEFAULT;
  if (!built.empty() && hasTemplate(built)) return built;
  return Error{
      "the viewer's page template (web/viewer.html) was not found beside the executable, in "
      "share/softshape/web or in " +
      (built.empty() ? std::string("the source tree") : built) + " (set SOFTSHAPE_WEB_DIR)"};
}

Status checkOptions(const PageOptions& options) {
  if (!(options.display_rate_hz >= kMinDisplayRate && options.display_rate_hz <= kMaxDisplayRate))
    return Error{fmt::format("display rate: value {} Hz: expected {:g}..{:g} Hz",
                             options.display_rate_hz,
                             kMinDisplayRate,
                             kMaxDisplayRate)};
  if (options.points_per_segment < kMinPointsPerSegment ||
      options.points_per_segment > kMaxPointsPerSegment)
    return Error{fmt::format("points per segment: value {}: expected an integer in {}..{}",
                             options.points_per_segment,
                             kMinPointsPerSegment,
                             kMaxPointsPerSegment)};
  return {};
}

Expected<Model> modelForLog(const runlog::LogFile& log, const PageOptions& options) {
  std::string robot = options.robot;
  std::string fallback;
  if (robot.empty()) {
    robot = stringOr(log.metadata, "robot", "");
    fallback = stringOr(log.metadata, "robot_source", "");
  }
  if (robot.empty())
    return Error{fmt::format("{}: which robot? the sidecar {} has no \"robot\" key (give --robot)",
                             log.path,
                             runlog::sidecarPath(log.path))};
  auto description = loadRobot(robot);
  if (!description && !fallback.empty() && fallback != robot) description = loadRobot(fallback);
  if (!description)
    return Error{fmt::format("{}: robot '{}': {}", log.path, robot, description.error().message)};
  return buildModel(*description);
}

nlohmann::json robotJson(const Model& model) {
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& s : model.segments)
    segments.push_back({{"name", s.name},
                        {"radius_m", s.radius},
                        {"rest_length_m", s.rest_length},
                        {"actuated", s.actuated}});
  nlohmann::json tendons = nlohmann::json::array();
  for (const auto& t : model.tendons)
    tendons.push_back(
        {{"name", t.name}, {"segment", t.segment}, {"offset_m", {t.offset.x(), t.offset.y()}}});
  nlohmann::json coordinates = nlohmann::json::array();
  for (int k = 0; k < model.nq; ++k)
    coordinates.push_back(
        {{"name", model.coordinateName(k)}, {"unit", model.isAngle(k) ? "rad" : "m"}});
  // The base frame: σ = 0 of the first segment.
  Data data(model);
  const VectorX zero = VectorX::Zero(model.nq);
  forwardKinematics(model, data, zero);
  const Isometry3 base = framePose(model, data, zero, 0, 0.0);
  const Vector3 o = base.translation();
  const Vector3 z = base.linear().col(2);
  return {{"name", model.name},
          {"base", {{"position", {o.x(), o.y(), o.z()}}, {"normal", {z.x(), z.y(), z.z()}}}},
          {"segments", std::move(segments)},
          {"tendons", std::move(tendons)},
          {"coordinates", std::move(coordinates)}};
}

Expected<nlohmann::json> caseJson(const Model& model,
                                  const runlog::LogFile& log,
                                  const PageOptions& options) {
  if (Status s = checkOptions(options); !s) return Error{s.message()};
  const runlog::Table& table = log.table;
  auto layout = runlog::findColumns(
      table, model, runlog::kTime | runlog::kState | runlog::kReference, log.path);
  if (!layout) {
    layout = runlog::findColumns(table, model, runlog::kTime | runlog::kState, log.path);
    if (!layout) return layout.error();
  }
  const bool has_ref =
      std::all_of(layout->ref.begin(), layout->ref.end(), [](int c) { return c >= 0; });
  const int nq = model.nq;
  // The drawn rows: up to the first non-finite state.
  int rows = 0;
  for (; rows < table.rows; ++rows) {
    bool finite = std::isfinite(table.at(rows, layout->t));
    for (int k = 0; k < nq && finite; ++k)
      finite = std::isfinite(table.at(rows, layout->q[static_cast<std::size_t>(k)]));
    if (!finite) break;
  }
  // The row nearest to each k / rate, and the last drawn row.
  std::vector<int> picked;
  if (rows > 0) {
    const double t0 = table.at(0, layout->t);
    const double t_end = table.at(rows - 1, layout->t);
    int r = 0;
    for (long k = 0;; ++k) {
      const double target = t0 + static_cast<double>(k) / options.display_rate_hz;
      if (target > t_end + 0.5 / options.display_rate_hz) break;
      while (r + 1 < rows && std::abs(table.at(r + 1, layout->t) - target) <=
                                 std::abs(table.at(r, layout->t) - target))
        ++r;
      if (picked.empty() || picked.back() != r) picked.push_back(r);
    }
    if (picked.back() != rows - 1) picked.push_back(rows - 1);
  }

  Data data(model);
  const int n = options.points_per_segment;
  Bounds bounds;
  nlohmann::json times = nlohmann::json::array();
  nlohmann::json backbones = nlohmann::json::array();
  nlohmann::json tendons = nlohmann::json::array();
  nlohmann::json normals = nlohmann::json::array();
  nlohmann::json ref_index = nlohmann::json::array();
  nlohmann::json ref_shapes = nlohmann::json::array();
  std::vector<nlohmann::json> q_series(static_cast<std::size_t>(nq), nlohmann::json::array());
  std::vector<nlohmann::json> ref_series(static_cast<std::size_t>(nq), nlohmann::json::array());
  std::vector<VectorX> distinct_refs;
  VectorX q(nq);
  VectorX ref(nq);
  Bounds ref_bounds;
  for (const int r : picked) {
    times.push_back(roundValue(table.at(r, layout->t)));
    for (int k = 0; k < nq; ++k) {
      q[k] = table.at(r, layout->q[static_cast<std::size_t>(k)]);
      q_series[static_cast<std::size_t>(k)].push_back(roundValue(q[k]));
    }
    nlohmann::json backbone = nlohmann::json::array();
    nlohmann::json frame_tendons = nlohmann::json::array();
    nlohmann::json frame_normals = nlohmann::json::array();
    appendShape(model, data, q, n, backbone, &frame_tendons, &frame_normals, bounds);
    backbones.push_back(std::move(backbone));
    tendons.push_back(std::move(frame_tendons));
    normals.push_back(std::move(frame_normals));
    if (!has_ref) continue;
    bool finite_ref = true;
    for (int k = 0; k < nq; ++k) {
      ref[k] = table.at(r, layout->ref[static_cast<std::size_t>(k)]);
      finite_ref = finite_ref && std::isfinite(ref[k]);
      ref_series[static_cast<std::size_t>(k)].push_back(
          std::isfinite(ref[k]) ? nlohmann::json(roundValue(ref[k])) : nlohmann::json(nullptr));
    }
    if (!finite_ref) {
      ref_index.push_back(-1);
      continue;
    }
    const auto found = std::find(distinct_refs.begin(), distinct_refs.end(), ref);
    if (found != distinct_refs.end()) {
      ref_index.push_back(found - distinct_refs.begin());
      continue;
    }
    ref_index.push_back(distinct_refs.size());
    distinct_refs.push_back(ref);
    nlohmann::json shape = nlohmann::json::array();
    appendShape(model, data, ref, n, shape, nullptr, nullptr, ref_bounds);
    ref_shapes.push_back(std::move(shape));
  }
  nlohmann::json out = {{"log", log.path},
                        {"rows", table.rows},
                        {"rows_drawn", rows},
                        {"log_end_s",
                         rows > 0 ? nlohmann::json(roundValue(table.at(rows - 1, layout->t)))
                                  : nlohmann::json(nullptr)},
                        {"t", std::move(times)},
                        {"backbone", std::move(backbones)},
                        {"tendons", std::move(tendons)},
                        {"normals", std::move(normals)},
                        {"q", std::move(q_series)},
                        {"bounds", boundsJson(bounds)}};
  if (has_ref) {
    out["ref"] = std::move(ref_series);
    out["ref_index"] = std::move(ref_index);
    out["ref_shapes"] = std::move(ref_shapes);
  }
  return out;
}

Expected<std::string> renderPage(const nlohmann::json& scene, const std::string& web_dir) {
  if (Status s = checkAvailable(); !s) return Error{s.message()};
  const fs::path dir(web_dir);
  std::map<std::string, std::string> files;
  for (const std::string name : {"viewer.html", "viewer.js", "viewer.css"}) {
    auto text = readFileBounded((dir / name).string(), kMaxTemplateBytes, "viewer template");
    if (!text) return text.error();
    files[name] = std::move(*text);
  }
  auto three = readFileBounded(threeJsPath(), kMaxTemplateBytes, "three.js");
  if (!three) return three.error();
  auto orbit = readFileBounded(orbitControlsPath(), kMaxTemplateBytes, "three.js OrbitControls");
  if (!orbit) return orbit.error();
  std::string page = files["viewer.html"];
  const std::string html = (dir / "viewer.html").string();
  // The scene last: its text is data and is never searched for markers.
  const std::array<std::pair<std::string_view, std::string>, 5> parts{{
      {"/*@VIEWER_CSS@*/", files["viewer.css"]},
      {"/*@THREE_JS@*/", inlineScript(std::move(*three))},
      {"/*@ORBIT_CONTROLS_JS@*/", inlineScript(std::move(*orbit))},
      {"/*@VIEWER_JS@*/", inlineScript(files["viewer.js"])},
      {"/*@SCENE_JSON@*/", jsonForScript(scene)},
  }};
  for (const auto& [marker, value] : parts) {
    // Find every marker before inserting anything, so inserted text cannot hold a marker.
    if (page.find(marker) == std::string::npos)
      return Error{fmt::format("{}: expected the marker {} exactly once", html, marker)};
  }
  std::vector<std::pair<std::size_t, std::size_t>> order;  // (position, part index)
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto at = page.find(parts[i].first);
    if (page.find(parts[i].first, at + 1) != std::string::npos)
      return Error{fmt::format("{}: expected the marker {} exactly once", html, parts[i].first)};
    order.emplace_back(at, i);
  }
  // Replace from the end so earlier positions stay valid.
  std::sort(order.begin(), order.end(), std::greater<>());
  for (const auto& [at, i] : order) page.replace(at, parts[i].first.size(), parts[i].second);
  return page;
}

Expected<PageInfo> writeRunPage(const std::string& log_path,
                                const std::string& out_path,
                                const PageOptions& options) {
  if (Status s = checkAvailable(); !s) return Error{s.message()};
  if (Status s = checkOptions(options); !s) return Error{s.message()};
  auto log = runlog::readLog(log_path);
  if (!log) return log.error();
  auto model = modelForLog(*log, options);
  if (!model) return model.error();
  auto c = caseJson(*model, *log, options);
  if (!c) return c.error();
  const std::string status = stringOr(log->metadata, "status", "ok");
  std::string name = stringOr(log->metadata, "controller", fs::path(log_path).stem().string());
  if (const std::string variation = stringOr(log->metadata, "variation", ""); !variation.empty())
    name += " " + variation;
  (*c)["name"] = name;
  (*c)["status"] = status;
  (*c)["message"] = stringOr(log->metadata, "message", "");
  const Bounds b = boundsOf((*c)["bounds"]);
  nlohmann::json scene = {
      {"format", kSceneFormat},
      {"version", kSceneVersion},
      {"title",
       options.title.empty() ? fmt::format("{} on {}: {}", name, model->name, log_path)
                             : options.title},
      {"scale", kPositionScale},
      {"points_per_segment", options.points_per_segment},
      {"display_rate_hz", options.display_rate_hz},
      {"robot", robotJson(*model)},
      {"bounds", boundsJson(b)},
      {"view", viewJson(b)},
      {"cases", nlohmann::json::array({std::move(*c)})}};
  return writePage(scene, out_path);
}

Expected<PageInfo> writeExperimentPage(const std::string& dir,
                                       const std::string& out_path,
                                       const PageOptions& options) {
  if (Status s = checkAvailable(); !s) return Error{s.message()};
  if (Status s = checkOptions(options); !s) return Error{s.message()};
  const std::string summary_path = (fs::path(dir) / "summary.json").string();
  auto text = readFileBounded(summary_path, kMaxSummaryBytes, "experiment summary");
  if (!text) return text.error();
  const nlohmann::json summary = nlohmann::json::parse(*text, nullptr, false);
  if (summary.is_discarded() || !summary.is_object() || !summary.contains("cases") ||
      !summary["cases"].is_array())
    return Error{summary_path +
                 ": expected a JSON object with a \"cases\" list (softshape experiment's summary)"};
  std::optional<Model> model;
  Bounds all;
  nlohmann::json cases = nlohmann::json::array();
  for (const auto& sc : summary["cases"]) {
    if (!sc.is_object()) return Error{summary_path + ": \"cases\": expected objects"};
    std::string name = stringOr(sc, "controller", "case");
    if (const std::string variation = stringOr(sc, "variation", ""); !variation.empty())
      name += " " + variation;
    nlohmann::json c = nlohmann::json::object();
    const std::string log_name = stringOr(sc, "log", "");
    if (!log_name.empty()) {
      auto log = runlog::readLog((fs::path(dir) / log_name).string());
      if (!log) return log.error();
      if (!model) {
        // The sidecar's robot (or --robot), else the summary's.
        auto m = modelForLog(*log, options);
        if (!m && options.robot.empty() && !stringOr(summary, "robot", "").empty()) {
          PageOptions from_summary = options;
          from_summary.robot = stringOr(summary, "robot", "");
          m = modelForLog(*log, from_summary);
        }
        if (!m) return m.error();
        model = std::move(*m);
      }
      auto drawn = caseJson(*model, *log, options);
      if (!drawn) return drawn.error();
      c = std::move(*drawn);
      const Bounds b = boundsOf(c["bounds"]);
      if (!b.empty()) {
        all.add(b.lo);
        all.add(b.hi);
      }
    } else {
      c["log"] = nullptr;
    }
    c["name"] = name;
    c["status"] = stringOr(sc, "status", "ok");
    c["message"] = stringOr(sc, "message", "");
    cases.push_back(std::move(c));
  }
  if (!model) {
    auto description =
        loadRobot(options.robot.empty() ? stringOr(summary, "robot", "") : options.robot);
    if (!description) return Error{summary_path + ": robot: " + description.error().message};
    auto m = buildModel(*description);
    if (!m) return m.error();
    model = std::move(*m);
  }
  const std::string title = options.title.empty()
                                ? fmt::format("{} on {}: {}",
                                              stringOr(summary, "experiment", "experiment"),
                                              model->name,
                                              stringOr(summary, "title", dir))
                                : options.title;
  nlohmann::json scene = {{"format", kSceneFormat},
                          {"version", kSceneVersion},
                          {"title", title},
                          {"scale", kPositionScale},
                          {"points_per_segment", options.points_per_segment},
                          {"display_rate_hz", options.display_rate_hz},
                          {"robot", robotJson(*model)},
                          {"bounds", boundsJson(all)},
                          {"view", viewJson(all)},
                          {"cases", std::move(cases)}};
  return writePage(scene, out_path);
}

std::string defaultRunPagePath(const std::string& log_path) {
  fs::path p(log_path);
  if (p.extension() == ".csv") p.replace_extension();
  return p.string() + ".html";
}

std::string writeExperimentViewer(const std::string& dir) {
  if (Status s = checkAvailable(); !s) return "viewer skipped: " + s.message();
  std::error_code ec;
  bool any_log = false;
  for (const auto& entry : fs::directory_iterator(fs::path(dir) / "logs", ec))
    any_log = any_log || entry.path().extension() == ".csv";
  if (!any_log) return "viewer skipped: no logs to draw (--no-logs)";
  const std::string out = (fs::path(dir) / "viewer.html").string();
  auto page = writeExperimentPage(dir, out);
  if (!page) return "viewer skipped: " + page.error().message;
  return fmt::format("viewer in {} ({:.1f} MB, open it in a browser)",
                     out,
                     static_cast<double>(page->bytes) / 1e6);
}

}  // namespace softshape::viewer
