#include "softshape/runlog/mat_export.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <utility>
#include <vector>

#include "softshape/runlog/columns.hpp"

#if SOFTSHAPE_HAVE_MATIO
#include <matio.h>
#endif

namespace softshape::runlog {

std::string columnUnit(const std::string& column) {
  const nlohmann::json units = columnUnits();
  std::string best;
  for (const auto& [key, value] : units.items()) {
    const bool match = column == key || column.rfind(key + "_", 0) == 0;
    if (match && key.size() > best.size()) best = key;
  }
  if (best.empty()) return {};
  const std::string unit = units[best].get<std::string>();
  const auto bar = unit.find('|');
  if (bar == std::string::npos) return unit;
  // "rad|m": the first for a bending coordinate, the second for an elongation (…_dL).
  const bool elongation = column.size() >= 3 && column.compare(column.size() - 3, 3, "_dL") == 0;
  return elongation ? unit.substr(bar + 1) : unit.substr(0, bar);
}

#if SOFTSHAPE_HAVE_MATIO

bool matExportAvailable() noexcept {
  return true;
}

namespace {

/// A valid MATLAB identifier: letters, digits, '_', starting with a letter, at most 63 chars.
std::string identifier(const std::string& name) {
  std::string id;
  for (const char c : name) id += std::isalnum(static_cast<unsigned char>(c)) != 0 ? c : '_';
  if (id.empty() || std::isalpha(static_cast<unsigned char>(id[0])) == 0) id = "x" + id;
  if (id.size() > 63) id.resize(63);
  return id;
}

struct VarFree {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarFree>;

Var text(const std::string& s) {
  std::size_t dims[2] = {1, s.size()};
  return Var(Mat_VarCreate(
      nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(s.data()), 0));  // NOLINT: matio
                                                                                   // copies (opt 0)
}

Var numbers(const std::vector<double>& v, bool column) {
  std::size_t dims[2] = {column ? v.size() : 1, column ? 1 : v.size()};
  return Var(Mat_VarCreate(
      nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()), 0));  // NOLINT:
                                                                                         // copied
}

Var cellOfText(const std::vector<std::string>& items) {
  std::size_t dims[2] = {1, items.size()};
  Var cell(Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (std::size_t i = 0; i < items.size(); ++i)
    Mat_VarSetCell(cell.get(), static_cast<int>(i), text(items[i]).release());
  return cell;
}

/// Fields of a struct: unique valid identifiers (a repeated one gets _2, _3, …) and their values.
Var structOf(const char* name, std::vector<std::pair<std::string, Var>> fields) {
  std::vector<std::string> ids;
  for (auto& field : fields) {
    std::string id = identifier(field.first);
    const std::string base = id;
    for (int k = 2; std::find(ids.begin(), ids.end(), id) != ids.end(); ++k)
      id = base.substr(0, 60) + "_" + std::to_string(k);
    ids.push_back(id);
  }
  std::vector<const char*> ptrs;
  for (const auto& id : ids) ptrs.push_back(id.c_str());
  ptrs.push_back(nullptr);
  const std::size_t dims[2] = {1, 1};
  Var s(Mat_VarCreateStruct2(name, 2, dims, ptrs.data()));
  if (!s) return s;
  for (std::size_t i = 0; i < fields.size(); ++i)
    Mat_VarSetStructFieldByName(s.get(), ids[i].c_str(), 0, fields[i].second.release());
  return s;
}

Var cellOf(std::vector<Var> items) {
  std::size_t dims[2] = {1, items.size()};
  Var cell(Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (std::size_t i = 0; i < items.size(); ++i)
    Mat_VarSetCell(cell.get(), static_cast<int>(i), items[i].release());
  return cell;
}

/// JSON as MATLAB data: an object a struct, a list of numbers a row vector, another list a cell
/// array, a number or boolean a double, a string char, null an empty double.
Var jsonValue(const nlohmann::json& v) {
  if (v.is_boolean()) return numbers({v.get<bool>() ? 1.0 : 0.0}, false);
  if (v.is_number()) return numbers({v.get<double>()}, false);
  if (v.is_string()) return text(v.get<std::string>());
  if (v.is_null()) return numbers({}, false);
  if (v.is_object()) {
    std::vector<std::pair<std::string, Var>> fields;
    for (const auto& item : v.items()) fields.emplace_back(item.key(), jsonValue(item.value()));
    return structOf(nullptr, std::move(fields));
  }
  const bool all_numbers =
      !v.empty() && std::all_of(v.begin(), v.end(), [](const auto& e) { return e.is_number(); });
  if (all_numbers) {
    std::vector<double> xs;
    for (const auto& e : v) xs.push_back(e.get<double>());
    return numbers(xs, false);
  }
  std::vector<Var> items;
  for (const auto& e : v) items.push_back(jsonValue(e));
  return cellOf(std::move(items));
}

/// A log as a struct: a field per column, columns, units, meta.
Var logStruct(const LogFile& log, const char* name) {
  const Table& t = log.table;
  std::vector<std::pair<std::string, Var>> fields;
  std::vector<std::string> names;
  std::vector<std::string> units;
  std::vector<double> column(static_cast<std::size_t>(t.rows));
  for (int c = 0; c < t.numColumns(); ++c) {
    const std::string& col = t.columns[static_cast<std::size_t>(c)];
    for (int r = 0; r < t.rows; ++r) column[static_cast<std::size_t>(r)] = t.at(r, c);
    fields.emplace_back(col, numbers(column, true));
    names.push_back(col);
    units.push_back(columnUnit(col));
  }
  fields.emplace_back("columns", cellOfText(names));
  fields.emplace_back("units", cellOfText(units));
  fields.emplace_back(
      "meta", jsonValue(log.metadata.is_object() ? log.metadata : nlohmann::json::object()));
  return structOf(name, std::move(fields));
}

Status writeAtomically(Var top, const std::string& path) {
  namespace fs = std::filesystem;
  if (!top) return Error{path + ": cannot build the MATLAB struct (libmatio)"};
  const std::string tmp = path + ".tmp";
  mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) return Error{path + ": cannot create the .mat file (" + tmp + ")"};
  const int rc = Mat_VarWrite(mat, top.get(), MAT_COMPRESSION_ZLIB);
  const int closed = Mat_Close(mat);
  std::error_code ec;
  if (rc != 0 || closed != 0) {
    fs::remove(tmp, ec);
    return Error{path + ": writing the .mat file failed (libmatio)"};
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Error{path + ": cannot move the written file into place: " + ec.message()};
  }
  return {};
}

}  // namespace

Status writeMatFile(const LogFile& log, const std::string& path, const std::string& variable) {
  return writeAtomically(logStruct(log, variable.c_str()), path);
}

Status writeMatResults(const nlohmann::json& summary,
                       const std::vector<LogFile>& logs,
                       const std::string& path,
                       const std::string& variable) {
  std::vector<Var> log_vars;
  std::vector<std::string> files;
  for (const LogFile& l : logs) {
    log_vars.push_back(logStruct(l, nullptr));
    files.push_back(std::filesystem::path(l.path).filename().string());
  }
  std::vector<std::pair<std::string, Var>> fields;
  fields.emplace_back("summary", jsonValue(summary));
  fields.emplace_back("log_files", cellOfText(files));
  fields.emplace_back("logs", cellOf(std::move(log_vars)));
  return writeAtomically(structOf(variable.c_str(), std::move(fields)), path);
}

#else

namespace {
constexpr const char* kNoMatio =
    ": this softshape was built without libmatio (install libmatio-dev, scripts/setup.sh does, "
    "and rebuild)";
}  // namespace

bool matExportAvailable() noexcept {
  return false;
}

Status writeMatFile(const LogFile& /*log*/, const std::string& path, const std::string& /*v*/) {
  return Error{path + kNoMatio};
}

Status writeMatResults(const nlohmann::json& /*summary*/,
                       const std::vector<LogFile>& /*logs*/,
                       const std::string& path,
                       const std::string& /*variable*/) {
  return Error{path + kNoMatio};
}

#endif

}  // namespace softshape::runlog
