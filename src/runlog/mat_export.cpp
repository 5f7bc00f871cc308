#include "softshape/runlog/mat_export.hpp"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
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

Var metaValue(const nlohmann::json& v) {
  if (v.is_boolean()) return numbers({v.get<bool>() ? 1.0 : 0.0}, false);
  if (v.is_number()) return numbers({v.get<double>()}, false);
  if (v.is_string()) return text(v.get<std::string>());
  if (v.is_array() && !v.empty()) {
    std::vector<double> xs;
    for (const auto& e : v) {
      if (!e.is_number()) return text(v.dump());
      xs.push_back(e.get<double>());
    }
    return numbers(xs, false);
  }
  return text(v.dump());
}

}  // namespace

Status writeMatFile(const LogFile& log, const std::string& path, const std::string& variable) {
  namespace fs = std::filesystem;
  const Table& t = log.table;
  std::vector<std::string> names;
  std::vector<std::string> units;
  std::vector<std::string> fields;
  for (const auto& c : t.columns) {
    names.push_back(c);
    units.push_back(columnUnit(c));
    fields.push_back(identifier(c));
  }
  std::vector<std::string> meta_keys;
  std::vector<std::string> meta_fields;
  if (log.metadata.is_object()) {
    for (const auto& [key, value] : log.metadata.items()) {
      meta_keys.push_back(key);
      meta_fields.push_back(identifier(key));
    }
  }
  std::vector<const char*> field_ptrs;
  for (const auto& f : fields) field_ptrs.push_back(f.c_str());
  for (const char* extra : {"columns", "units", "meta"}) field_ptrs.push_back(extra);
  field_ptrs.push_back(nullptr);
  std::vector<const char*> meta_ptrs;
  for (const auto& f : meta_fields) meta_ptrs.push_back(f.c_str());
  meta_ptrs.push_back(nullptr);

  const std::size_t dims[2] = {1, 1};
  Var top(Mat_VarCreateStruct2(variable.c_str(), 2, dims, field_ptrs.data()));
  Var meta(Mat_VarCreateStruct2(nullptr, 2, dims, meta_ptrs.data()));
  if (!top || !meta) return Error{path + ": cannot build the MATLAB struct (libmatio)"};
  std::vector<double> column(static_cast<std::size_t>(t.rows));
  for (int c = 0; c < t.numColumns(); ++c) {
    for (int r = 0; r < t.rows; ++r) column[static_cast<std::size_t>(r)] = t.at(r, c);
    Mat_VarSetStructFieldByName(
        top.get(), fields[static_cast<std::size_t>(c)].c_str(), 0, numbers(column, true).release());
  }
  Mat_VarSetStructFieldByName(top.get(), "columns", 0, cellOfText(names).release());
  Mat_VarSetStructFieldByName(top.get(), "units", 0, cellOfText(units).release());
  for (std::size_t i = 0; i < meta_keys.size(); ++i)
    Mat_VarSetStructFieldByName(
        meta.get(), meta_fields[i].c_str(), 0, metaValue(log.metadata[meta_keys[i]]).release());
  Mat_VarSetStructFieldByName(top.get(), "meta", 0, meta.release());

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

#else

bool matExportAvailable() noexcept {
  return false;
}

Status writeMatFile(const LogFile& /*log*/, const std::string& path, const std::string& /*v*/) {
  return Error{path +
               ": this softshape was built without libmatio (install libmatio-dev, "
               "scripts/setup.sh does, and rebuild)"};
}

#endif

}  // namespace softshape::runlog
