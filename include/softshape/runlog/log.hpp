#pragma once
// The softshape run log on disk (docs/log-format.md): `<name>.csv`, a plain CSV (one header row of
// column names, one row per tick, every value printed with %.17g so it reads back bit for bit, NaN
// as "nan"), and the sidecar `<name>.csv.json` holding one JSON object of metadata. Nothing but
// the header and numbers is in the CSV, so pandas.read_csv(path) and
// numpy.genfromtxt(path, delimiter=",", names=True) read it without options.
//
// writeLog() is the only writer and readLog() the only reader. Writing is atomic: both files are
// written to temporaries in the target folder, every write, the flush, fsync and close are
// checked, then the temporaries are renamed over the targets (sidecar first, CSV last); on any
// failure the temporaries are removed and the Error names the path and the OS error.

#include <cstdint>
#include <cstdio>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "softshape/core/expected.hpp"
#include "softshape/runlog/table.hpp"

namespace softshape::runlog {

inline constexpr std::string_view kFormatName = "softshape-log";  ///< metadata "format"
inline constexpr int kFormatVersion = 1;                          ///< metadata "format_version"
/// Largest seed a log records: 2^53 − 1, so every JSON reader (Python, JavaScript, pandas) holds
/// it exactly as a double. writeLog() rejects larger seeds.
inline constexpr std::uint64_t kMaxSeed = (std::uint64_t{1} << 53U) - 1U;

/// Software version and git commit recorded in the metadata ("0.1.0", "unknown" until the core
/// module provides them).
[[nodiscard]] std::string softwareVersion();
[[nodiscard]] std::string softwareGitHash();

/// `<csv_path>.json`.
[[nodiscard]] std::string sidecarPath(const std::string& csv_path);

/// The keys every log gets: format, format_version, version, git_hash, columns_units. Callers add
/// robot, robot_source, path, backend, controller, gains, integrator, rtol, seed, rate_hz,
/// duration_s (docs/log-format.md lists them).
[[nodiscard]] nlohmann::json baseMetadata();

/// Checks a metadata object: a JSON object (or null); "format", when present, is
/// "softshape-log"; "format_version", when present, is an integer 1…kFormatVersion; "seed", when
/// present and not null, is an integer in [0, kMaxSeed].
[[nodiscard]] Status checkMetadata(const nlohmann::json& metadata);

/// Checks a table before writing: ≥ 1 column, every name valid ([A-Za-z0-9_]+) and unique, and
/// values holding at least rows × columns numbers.
[[nodiscard]] Status checkTable(const Table& table);

/// The header line of a log with these columns: the names joined by ',' and a '\n'.
[[nodiscard]] std::string headerLine(std::span<const std::string> columns);
/// Appends one row as every softshape log writes it (%.17g, every NaN as "nan", ',' between values,
/// '\n' at the end) to `out`: the row writer of streamed logs (a rig's log thread). Returns false
/// when the write failed. No allocation.
[[nodiscard]] bool writeRow(std::FILE* out, std::span<const double> row) noexcept;

/// Writes the CSV text (header row, rows with %.17g, NaN as "nan") of `table` to `out`. No checks:
/// writeLog() is the checked, atomic writer.
void writeCsv(std::ostream& out, const Table& table);
/// Same into a C stream, flushed at the end; every write and the flush are checked. Error
/// "<name>: write failed: <strerror>" on the first failure.
[[nodiscard]] Status writeCsv(std::FILE* out, const Table& table, const std::string& name);

/// Writes `csv_path` and `sidecarPath(csv_path)` completely or not at all. The metadata is
/// baseMetadata() overlaid with `metadata` (which must pass checkMetadata()). The table must pass
/// checkTable(). An existing target that is not a regular file (e.g. /dev/full) is refused.
[[nodiscard]] Status writeLog(const std::string& csv_path,
                              const Table& table,
                              const nlohmann::json& metadata);

/// Writes `text` to `path` completely or not at all (temporary file in the same folder, every
/// write, the flush, fsync and close checked, then renamed over `path`): the writer of every
/// other file the project writes (tables, summaries, run files). Error "<path>: <reason>".
[[nodiscard]] Status writeTextFile(const std::string& path, std::string_view text);

/// Largest log readLog() reads: 2 GiB (a run of ClosedLoop's 2·10⁶-tick limit with about 50
/// columns); a larger file, or anything that is not a regular file (/dev/zero, a pipe), is
/// refused before it is read.
inline constexpr std::uint64_t kMaxLogBytes = std::uint64_t{1} << 31;
/// Largest sidecar readLog() reads: 16 MiB.
inline constexpr std::uint64_t kMaxSidecarBytes = std::uint64_t{1} << 24;

/// A log read back.
struct LogFile {
  Table table;
  nlohmann::json metadata = nlohmann::json::object();  ///< {} when there is no sidecar
  std::string path;                                    ///< the CSV path
  bool legacy{false};  ///< read from the old format (metadata in a first "# {json}" line)
};

/// Reads a log strictly: a header row of unique non-empty names, then rows with exactly one
/// number per column (strtod syntax without spaces; nan, inf, -inf accepted); "\r\n" line ends
/// and a missing final newline are accepted, blank lines are not. Errors read
/// "<file>:<line>:<col>: <message>". The sidecar is optional; when the first line starts with
/// "# " it is the old format's JSON metadata (used when there is no sidecar).
[[nodiscard]] Expected<LogFile> readLog(const std::string& csv_path);
/// The same on text in memory; `name` is used in error messages. `legacy_metadata` receives the
/// "# {json}" line's object, if any.
[[nodiscard]] Expected<Table> parseCsv(std::string_view text,
                                       const std::string& name,
                                       nlohmann::json* legacy_metadata = nullptr);

}  // namespace softshape::runlog
