#include "softshape/runlog/log.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <system_error>
#include <unistd.h>

#include "softshape/core/read_file.hpp"
#include "softshape/core/text.hpp"
#include "softshape/core/version.hpp"
#include "softshape/runlog/columns.hpp"

namespace softshape::runlog {
namespace {

/// One value as the log writes it: %.17g (exact round trip), every NaN as "nan".
int formatValue(char* buf, std::size_t size, double v) {
  if (std::isnan(v)) return std::snprintf(buf, size, "nan");
  return std::snprintf(buf, size, "%.17g", v);
}

std::string osError(int err) {
  return std::strerror(err);
}

/// A temporary file next to `target`, removed by the destructor unless committed.
class TempFile {
 public:
  explicit TempFile(const std::string& target) : target_(target) {}
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile(TempFile&&) = delete;
  TempFile& operator=(TempFile&&) = delete;
  ~TempFile() {
    if (file_ != nullptr) (void)std::fclose(file_);
    if (!path_.empty()) (void)::unlink(path_.c_str());
  }

  /// Creates the temporary (mode 0644) in the target's folder.
  Status open() {
    const auto slash = target_.rfind('/');
    const std::string dir =
        slash == std::string::npos ? std::string() : target_.substr(0, slash + 1);
    const std::string base = slash == std::string::npos ? target_ : target_.substr(slash + 1);
    std::string templ = dir + "." + base + ".tmp.XXXXXX";
    const int fd = ::mkstemp(templ.data());
    if (fd < 0) {
      const int err = errno;
      return Error{fmt::format(
          "{}: cannot create a temporary file in its folder: {}", target_, osError(err))};
    }
    path_ = templ;
    (void)::fchmod(fd, 0644);
    file_ = ::fdopen(fd, "w");
    if (file_ == nullptr) {
      const int err = errno;
      (void)::close(fd);
      return Error{fmt::format("{}: {}", target_, osError(err))};
    }
    return {};
  }
  [[nodiscard]] std::FILE* file() const noexcept { return file_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

  /// Flushes, fsyncs and closes; every step checked.
  Status close() {
    std::FILE* f = file_;
    file_ = nullptr;
    int err = 0;
    errno = 0;
    if (std::fflush(f) != 0 || std::ferror(f) != 0) err = errno != 0 ? errno : EIO;
    if (err == 0 && ::fsync(::fileno(f)) != 0) err = errno;
    if (std::fclose(f) != 0 && err == 0) err = errno;
    if (err != 0) return Error{fmt::format("{}: write failed: {}", target_, osError(err))};
    return {};
  }

  /// Renames the temporary over the target.
  Status commit() {
    if (std::rename(path_.c_str(), target_.c_str()) != 0) {
      const int err = errno;
      return Error{
          fmt::format("{}: cannot rename the temporary file over it: {}", target_, osError(err))};
    }
    path_.clear();
    return {};
  }

 private:
  std::string target_;
  std::string path_;
  std::FILE* file_{nullptr};
};

/// Refuses a target that exists and is not a regular file (a device, a folder, …).
Status checkTarget(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    return Error{fmt::format("{}: exists and is not a regular file", path)};
  return {};
}

Status writeText(std::FILE* f, std::string_view text, const std::string& name) {
  errno = 0;
  if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f) != text.size()) {
    const int err = errno != 0 ? errno : EIO;
    return Error{fmt::format("{}: write failed: {}", name, osError(err))};
  }
  return {};
}

/// Bad input in a message: at most 40 bytes of it.
constexpr std::size_t kExcerptBytes = 40;

/// Parses one field: optional sign, then what std::from_chars accepts (decimal, exponent, inf,
/// infinity, nan). The whole field must be consumed.
bool parseNumber(std::string_view field, double& v) {
  if (field.empty()) return false;
  std::string_view s = field;
  if (s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.front() == '+' || s.front() == ' ' || s.front() == '\t') return false;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  return res.ec == std::errc() && res.ptr == s.data() + s.size();
}

}  // namespace

std::string softwareVersion() {
  return std::string(softshape::version());
}
std::string softwareGitHash() {
  return std::string(softshape::gitHash());
}

std::string sidecarPath(const std::string& csv_path) {
  return csv_path + ".json";
}

nlohmann::json baseMetadata() {
  nlohmann::json j = nlohmann::json::object();
  j["format"] = kFormatName;
  j["format_version"] = kFormatVersion;
  j["version"] = softwareVersion();
  j["git_hash"] = softwareGitHash();
  j["columns_units"] = columnUnits();
  return j;
}

Status checkMetadata(const nlohmann::json& m) {
  if (m.is_null()) return {};
  if (!m.is_object()) return Error{"log metadata: expected a JSON object, got " + m.dump()};
  if (m.contains("format") && m["format"] != kFormatName)
    return Error{
        fmt::format("log metadata: format {}: expected \"{}\"", m["format"].dump(), kFormatName)};
  if (m.contains("format_version")) {
    const auto& v = m["format_version"];
    if (!v.is_number_integer() || v.get<std::int64_t>() < 1 ||
        v.get<std::int64_t>() > kFormatVersion)
      return Error{fmt::format(
          "log metadata: format_version {}: expected an integer 1…{}", v.dump(), kFormatVersion)};
  }
  if (m.contains("seed") && !m["seed"].is_null()) {
    const auto& s = m["seed"];
    const bool ok =
        (s.is_number_unsigned() && s.get<std::uint64_t>() <= kMaxSeed) ||
        (s.is_number_integer() && !s.is_number_unsigned() && s.get<std::int64_t>() >= 0 &&
         static_cast<std::uint64_t>(s.get<std::int64_t>()) <= kMaxSeed);
    if (!ok)
      return Error{fmt::format(
          "log metadata: seed {}: expected an integer in [0, 2^53 - 1 = {}] (so that every JSON "
          "reader holds it exactly)",
          s.dump(),
          kMaxSeed)};
  }
  return {};
}

Status checkTable(const Table& table) {
  if (table.columns.empty()) return Error{"log table: no columns"};
  std::set<std::string_view> seen;
  for (const auto& name : table.columns) {
    if (!isValidColumnName(name))
      return Error{fmt::format(
          "log table: column name '{}': expected only [A-Za-z0-9_] (use runlog::sanitizeName)",
          name)};
    if (!seen.insert(name).second)
      return Error{fmt::format("log table: column '{}' appears twice", name)};
  }
  if (table.rows < 0 ||
      table.values.size() < static_cast<std::size_t>(table.rows) * table.columns.size())
    return Error{fmt::format("log table: {} rows × {} columns but only {} values",
                             table.rows,
                             table.columns.size(),
                             table.values.size())};
  return {};
}

std::string headerLine(std::span<const std::string> columns) {
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) line += ',';
    line += columns[c];
  }
  line += '\n';
  return line;
}

bool writeRow(std::FILE* out, std::span<const double> row) noexcept {
  char buf[32];
  bool ok = true;
  for (std::size_t c = 0; c < row.size(); ++c) {
    if (c) ok = std::fputc(',', out) != EOF && ok;
    const int n = formatValue(buf, sizeof buf, row[c]);
    ok = std::fwrite(buf, 1, static_cast<std::size_t>(n), out) == static_cast<std::size_t>(n) && ok;
  }
  return std::fputc('\n', out) != EOF && ok;
}

void writeCsv(std::ostream& out, const Table& table) {
  for (int c = 0; c < table.numColumns(); ++c) {
    out << (c ? "," : "") << table.columns[static_cast<std::size_t>(c)];
  }
  out << '\n';
  char buf[32];
  for (int r = 0; r < table.rows; ++r) {
    for (int c = 0; c < table.numColumns(); ++c) {
      (void)formatValue(buf, sizeof buf, table.at(r, c));
      out << (c ? "," : "") << buf;
    }
    out << '\n';
  }
}

Status writeCsv(std::FILE* out, const Table& table, const std::string& name) {
  std::string line;
  for (int c = 0; c < table.numColumns(); ++c) {
    if (c) line += ',';
    line += table.columns[static_cast<std::size_t>(c)];
  }
  line += '\n';
  char buf[32];
  for (int r = 0; r < table.rows; ++r) {
    for (int c = 0; c < table.numColumns(); ++c) {
      if (c) line += ',';
      const int n = formatValue(buf, sizeof buf, table.at(r, c));
      line.append(buf, static_cast<std::size_t>(n));
    }
    line += '\n';
    if (line.size() >= 1U << 16U) {
      if (auto s = writeText(out, line, name); !s) return s;
      line.clear();
    }
  }
  if (auto s = writeText(out, line, name); !s) return s;
  errno = 0;
  if (std::fflush(out) != 0 || std::ferror(out) != 0) {
    const int err = errno != 0 ? errno : EIO;
    return Error{fmt::format("{}: write failed: {}", name, osError(err))};
  }
  return {};
}

Status writeLog(const std::string& csv_path, const Table& table, const nlohmann::json& metadata) {
  if (auto s = checkTable(table); !s) return Error{csv_path + ": " + s.message()};
  if (auto s = checkMetadata(metadata); !s) return Error{csv_path + ": " + s.message()};
  const std::string sidecar = sidecarPath(csv_path);
  if (auto s = checkTarget(csv_path); !s) return s;
  if (auto s = checkTarget(sidecar); !s) return s;
  nlohmann::json meta = baseMetadata();
  if (metadata.is_object()) {
    for (const auto& [key, value] : metadata.items()) meta[key] = value;
  }

  TempFile csv(csv_path);
  TempFile side(sidecar);
  if (auto s = csv.open(); !s) return s;
  if (auto s = writeCsv(csv.file(), table, csv_path); !s) return s;
  if (auto s = csv.close(); !s) return s;
  if (auto s = side.open(); !s) return s;
  if (auto s = writeText(side.file(), meta.dump(2) + "\n", sidecar); !s) return s;
  if (auto s = side.close(); !s) return s;
  // The CSV appearing is the commit point: sidecar first.
  if (auto s = side.commit(); !s) return s;
  if (auto s = csv.commit(); !s) {
    (void)::unlink(sidecar.c_str());
    return s;
  }
  return {};
}

Status writeTextFile(const std::string& path, std::string_view text) {
  if (auto s = checkTarget(path); !s) return s;
  TempFile file(path);
  if (auto s = file.open(); !s) return s;
  if (auto s = writeText(file.file(), text, path); !s) return s;
  if (auto s = file.close(); !s) return s;
  return file.commit();
}

Expected<Table> parseCsv(std::string_view text,
                         const std::string& name,
                         nlohmann::json* legacy_metadata) {
  Table table;
  std::size_t pos = 0;
  int line_no = 0;
  bool have_header = false;
  std::set<std::string_view> seen;
  const auto err = [&](std::size_t col, const std::string& msg) {
    return Error{fmt::format("{}:{}:{}: {}", name, line_no, col, msg)};
  };
  while (pos < text.size()) {
    ++line_no;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1 && line.substr(0, 2) == "# ") {
      auto j = nlohmann::json::parse(line.substr(2), nullptr, false);
      if (j.is_discarded() || !j.is_object())
        return err(3, "the old format's metadata line: expected a JSON object");
      if (legacy_metadata != nullptr) *legacy_metadata = std::move(j);
      continue;
    }
    if (line.empty()) return err(1, "empty line");
    if (!have_header) {
      std::size_t start = 0;
      for (;;) {
        const std::size_t comma = line.find(',', start);
        const std::string_view cell = line.substr(
            start, comma == std::string_view::npos ? line.size() - start : comma - start);
        if (cell.empty()) return err(start + 1, "empty column name");
        if (!seen.insert(cell).second)
          return err(start + 1,
                     fmt::format("column '{}' appears twice", excerpt(cell, kExcerptBytes)));
        table.columns.emplace_back(cell);
        if (comma == std::string_view::npos) break;
        start = comma + 1;
      }
      have_header = true;
      continue;
    }
    std::size_t start = 0;
    int col = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      const std::string_view cell =
          line.substr(start, comma == std::string_view::npos ? line.size() - start : comma - start);
      if (col >= table.numColumns())
        return err(start + 1,
                   fmt::format("more values than the {} header columns", table.numColumns()));
      double v = 0.0;
      if (!parseNumber(cell, v))
        return err(start + 1,
                   fmt::format("column '{}': '{}' is not a number",
                               excerpt(table.columns[static_cast<std::size_t>(col)], kExcerptBytes),
                               excerpt(cell, kExcerptBytes)));
      table.values.push_back(v);
      ++col;
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (col != table.numColumns())
      return err(
          line.size() + 1,
          fmt::format("{} values, expected {} (one per header column)", col, table.numColumns()));
    ++table.rows;
  }
  if (!have_header) return Error{fmt::format("{}:{}:1: no header row", name, line_no + 1)};
  return table;
}

Expected<LogFile> readLog(const std::string& csv_path) {
  auto text_or = readFileBounded(csv_path, kMaxLogBytes, "log");
  if (!text_or) return text_or.error();
  const std::string& text = *text_or;
  LogFile log;
  log.path = csv_path;
  nlohmann::json legacy;
  auto table = parseCsv(text, csv_path, &legacy);
  if (!table) return table.error();
  log.table = std::move(*table);
  log.legacy = !legacy.is_null();
  if (log.legacy) log.metadata = std::move(legacy);

  const std::string sidecar = sidecarPath(csv_path);
  struct stat st {};
  if (::stat(sidecar.c_str(), &st) == 0) {
    auto json_text = readFileBounded(sidecar, kMaxSidecarBytes, "log's sidecar");
    if (!json_text) return json_text.error();
    auto j = nlohmann::json::parse(*json_text, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      return Error{fmt::format("{}: expected one JSON object", sidecar)};
    if (auto s = checkMetadata(j); !s) return Error{sidecar + ": " + s.message()};
    log.metadata = std::move(j);
  }
  return log;
}

}  // namespace softshape::runlog
