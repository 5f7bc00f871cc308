#pragma once
// The interactive viewer (docs/visualisation.md): one self-contained HTML page next to a run log or
// an experiment folder. The geometry is computed here from the log through the model's kinematics
// (backbone, tendons and segment-tip platforms per displayed frame, positions rounded to µm) and
// embedded as JSON into the page template of web/ together with three.js (Debian libjs-three,
// inlined), so the page opens offline from a file and does no kinematics itself.
//
// Scene JSON (format "softshape-viewer", version 1): positions are integers in µm (multiply by
// `scale` = 1e-6 for metres), unit vectors are integers in millionths; per case the frames hold
// the log row nearest to each k / display_rate_hz (and the last finite row). In the page, the
// backbone, tendons and normals of every frame after the first are differences from the previous
// frame ("frames_encoding": "delta"; caseJson() returns them whole).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/model/model.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::viewer {

inline constexpr std::string_view kSceneFormat = "softshape-viewer";
inline constexpr int kSceneVersion = 1;
/// Metres per stored position unit: positions are integer micrometres.
inline constexpr double kPositionScale = 1e-6;
/// Lowest and highest display rate [Hz].
inline constexpr double kMinDisplayRate = 1.0;
inline constexpr double kMaxDisplayRate = 200.0;
/// Fewest and most backbone samples per segment.
inline constexpr int kMinPointsPerSegment = 2;
inline constexpr int kMaxPointsPerSegment = 64;

struct PageOptions {
  double display_rate_hz{30.0};  ///< frames per second of run time [Hz], 1…200
  int points_per_segment{8};     ///< backbone samples per segment (tendons use the same σ), 2…64
  /// Built-in robot name or robot file; empty: the log sidecar's "robot" (then "robot_source").
  std::string robot;
  std::string title;  ///< page title; empty: from the log or summary
};

/// What a written page holds.
struct PageInfo {
  std::string path;
  std::uint64_t bytes{0};
  int cases{0};
  int frames{0};  ///< summed over the cases
};

/// The three.js files this build inlines (found at configure time under
/// /usr/share/javascript/three); empty when libjs-three was not found.
[[nodiscard]] std::string threeJsPath();
[[nodiscard]] std::string orbitControlsPath();
/// Whether pages can be written: three.js was found at configure time and is still readable.
/// Otherwise the Error says what is missing and how to install it.
[[nodiscard]] Status checkAvailable();

/// The folder holding viewer.html, viewer.js and viewer.css: $SOFTSHAPE_WEB_DIR, else web/ or
/// share/softshape/web/ in a folder above the running executable (the source tree, an installed
/// prefix), else web/ of the source tree this library was built from.
[[nodiscard]] Expected<std::string> findWebDir();

/// Checks the options; the Error names the option, its value and the range.
[[nodiscard]] Status checkOptions(const PageOptions& options);

/// The robot of a log: options.robot, else the sidecar's "robot", else its "robot_source".
[[nodiscard]] Expected<Model> modelForLog(const runlog::LogFile& log, const PageOptions& options);

/// The static part of the scene for `model`: segment names, radii and rest lengths [m], tendon
/// names, segments and offsets [m], coordinate names and units.
[[nodiscard]] nlohmann::json robotJson(const Model& model);

/// One case of the scene from a log: frame times [s], backbone points (µm, base to tip,
/// N·points_per_segment + 1 per frame), tendon polylines (µm, from the base to the tip of the
/// tendon's segment, at its cross-section offset), segment-tip normals (millionths), q and the
/// reference per coordinate (rad or m, rounded to 1e-6) and the distinct reference shapes. Rows
/// after the first non-finite q are left out ("log_end_s" says where the drawn run ends).
[[nodiscard]] Expected<nlohmann::json> caseJson(const Model& model,
                                                const runlog::LogFile& log,
                                                const PageOptions& options);

/// The page: the template of `web_dir` with three.js, OrbitControls, the script, the style and
/// `scene` inlined. The scene's '<' are written as \u003c so no string in it can end the script.
[[nodiscard]] Expected<std::string> renderPage(const nlohmann::json& scene,
                                               const std::string& web_dir);

/// Writes the viewer of one run log (`out_path`, atomically). Errors name the log, the robot, the
/// template or the output file.
[[nodiscard]] Expected<PageInfo> writeRunPage(const std::string& log_path,
                                              const std::string& out_path,
                                              const PageOptions& options = {});

/// Writes the viewer of an experiment folder (summary.json, logs/): every case of the summary in
/// its order, with its status and message; a case without a log is listed, not drawn.
[[nodiscard]] Expected<PageInfo> writeExperimentPage(const std::string& dir,
                                                     const std::string& out_path,
                                                     const PageOptions& options = {});

/// The page of a log by default: the log's path with ".csv" replaced by ".html" (run.csv →
/// run.html; another name gets ".html" appended).
[[nodiscard]] std::string defaultRunPagePath(const std::string& log_path);

/// `softshape experiment`'s viewer: writes <dir>/viewer.html (default options) and returns the
/// line to print, "viewer in <dir>/viewer.html (<size> MB, open it in a browser)", or why no page
/// was written ("viewer skipped: ...": no three.js, no logs, an error).
[[nodiscard]] std::string writeExperimentViewer(const std::string& dir);

}  // namespace softshape::viewer
