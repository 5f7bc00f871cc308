#pragma once
// A run log as a MATLAB/Octave struct in a .mat file (MAT 5, zlib-compressed; libmatio):
// one field per column (a column vector, named as in the log, made a valid MATLAB identifier),
// `columns` and `units` (cell arrays of the log's column names and their units, from the
// sidecar vocabulary columnUnits()), and `meta` (the sidecar as MATLAB data: objects as structs,
// numbers and booleans as doubles, strings as char, numeric lists as row vectors, other lists as
// cell arrays). An experiment's results likewise (writeMatResults). `softshape export LOG|DIR
// --mat out.mat` (docs/log-format.md "MATLAB and Octave").

#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::runlog {

/// Whether this build can write .mat files (libmatio was found).
[[nodiscard]] bool matExportAvailable() noexcept;

/// Writes `log` as the struct `variable` into `path`, atomically (a temporary file in the same
/// folder, renamed over `path`). Errors name the file; without libmatio an Error says so.
[[nodiscard]] Status writeMatFile(const LogFile& log,
                                  const std::string& path,
                                  const std::string& variable = "log");

/// Writes an experiment's results as the struct `variable` into `path`, atomically: `summary`
/// (the summary.json: objects as structs, numeric lists as row vectors, other lists as cell
/// arrays, null as []), `log_files` (the logs' file names) and `logs` (a cell array of log
/// structs as writeMatFile() writes them).
[[nodiscard]] Status writeMatResults(const nlohmann::json& summary,
                                     const std::vector<LogFile>& logs,
                                     const std::string& path,
                                     const std::string& variable = "results");

/// The unit of a log column from columnUnits() ("rad" or "m" for a q_ column by its coordinate,
/// "" for a column outside the vocabulary).
[[nodiscard]] std::string columnUnit(const std::string& column);

}  // namespace softshape::runlog
