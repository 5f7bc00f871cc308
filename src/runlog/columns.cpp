#include "softshape/runlog/columns.hpp"

#include <fmt/format.h>
#include <set>

namespace softshape::runlog {
namespace {

bool isNameChar(char c) noexcept {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

/// Appends prefix + id for every id.
void addGroup(std::vector<std::string>& names,
              std::string_view prefix,
              const std::vector<std::string>& ids) {
  for (const auto& id : ids) names.push_back(std::string(prefix) + id);
}

}  // namespace

bool isValidColumnName(std::string_view name) noexcept {
  if (name.empty()) return false;
  for (const char c : name) {
    if (!isNameChar(c)) return false;
  }
  return true;
}

std::string sanitizeName(std::string_view name) {
  if (name.empty()) return "_";
  std::string out(name);
  for (char& c : out) {
    if (!isNameChar(c)) c = '_';
  }
  return out;
}

std::vector<std::string> coordinateIds(const Model& model) {
  std::vector<std::string> ids;
  ids.reserve(static_cast<std::size_t>(model.nq));
  for (int k = 0; k < model.nq; ++k) ids.push_back(sanitizeName(model.coordinateName(k)));
  return ids;
}

std::vector<std::string> tendonIds(const Model& model) {
  std::vector<std::string> ids;
  const auto& tendons = model.tendons;
  for (std::size_t j = 0; j < tendons.size(); ++j) {
    ids.push_back(tendons[j].name.empty() ? fmt::format("T{}", j + 1)
                                          : sanitizeName(tendons[j].name));
  }
  // A model built without a description (tests) still has tendon Jacobian columns.
  for (auto j = static_cast<Eigen::Index>(ids.size()); j < model.tendon_jacobian.cols(); ++j) {
    ids.push_back(fmt::format("T{}", j + 1));
  }
  return ids;
}

std::vector<std::string> motorIds(const Model& model) {
  std::vector<std::string> ids;
  const auto& motors = model.motors;
  for (std::size_t m = 0; m < motors.size(); ++m) {
    ids.push_back(motors[m].name.empty() ? fmt::format("M{}", m + 1)
                                         : sanitizeName(motors[m].name));
  }
  return ids;
}

std::vector<std::string> columnNames(const Model& model) {
  const auto coords = coordinateIds(model);
  const auto tendons = tendonIds(model);
  const auto motors = motorIds(model);
  std::vector<std::string> names;
  names.reserve(1 + 6 * coords.size() + 2 * tendons.size() + 2 * motors.size() + 4);
  names.emplace_back("t");
  addGroup(names, "q_", coords);
  addGroup(names, "qd_", coords);
  addGroup(names, "q_est_", coords);
  addGroup(names, "qd_est_", coords);
  addGroup(names, "ref_", coords);
  addGroup(names, "tau_", coords);
  addGroup(names, "F_cmd_", tendons);
  addGroup(names, "F_", tendons);
  addGroup(names, "i_cmd_", motors);
  addGroup(names, "i_", motors);
  names.emplace_back("status_stack");
  names.emplace_back("status_backend");
  names.emplace_back("tick_io_s");
  names.emplace_back("tick_compute_s");
  return names;
}

Expected<ColumnLayout> standardLayout(const Model& model) {
  Table table;
  table.columns = columnNames(model);
  std::set<std::string> seen;
  for (const auto& name : table.columns) {
    if (!seen.insert(name).second)
      return Error{fmt::format(
          "robot '{}': two log columns are named '{}' (names from the robot file are sanitised "
          "to [A-Za-z0-9_]: rename a coordinate, tendon or motor)",
          model.name,
          name)};
  }
  return findColumns(table, model, kAllGroups, "(standard layout)");
}

Expected<Table> makeTable(const Model& model, int rows) {
  auto layout = standardLayout(model);
  if (!layout) return layout.error();
  Table table;
  table.columns = columnNames(model);
  table.reserve(rows);
  return table;
}

Expected<ColumnLayout> findColumns(const Table& table,
                                   const Model& model,
                                   unsigned required,
                                   const std::string& file) {
  const auto coords = coordinateIds(model);
  const auto tendons = tendonIds(model);
  const auto motors = motorIds(model);
  ColumnLayout layout;
  std::string missing;
  const auto find = [&](const std::string& name, unsigned group) {
    const int c = table.column(name);
    if (c < 0 && (required & group) != 0U && missing.empty()) missing = name;
    return c;
  };
  const auto findGroup = [&](std::vector<int>& out,
                             std::string_view prefix,
                             const std::vector<std::string>& ids,
                             unsigned group) {
    out.clear();
    for (const auto& id : ids) out.push_back(find(std::string(prefix) + id, group));
  };
  layout.t = find("t", kTime);
  findGroup(layout.q, "q_", coords, kState);
  findGroup(layout.qd, "qd_", coords, kState);
  findGroup(layout.q_est, "q_est_", coords, kEstimate);
  findGroup(layout.qd_est, "qd_est_", coords, kEstimate);
  findGroup(layout.ref, "ref_", coords, kReference);
  findGroup(layout.tau, "tau_", coords, kTorque);
  findGroup(layout.f_cmd, "F_cmd_", tendons, kTensionCommand);
  findGroup(layout.f, "F_", tendons, kTension);
  findGroup(layout.i_cmd, "i_cmd_", motors, kCurrentCommand);
  findGroup(layout.i, "i_", motors, kCurrent);
  layout.status_stack = find("status_stack", kStatus);
  layout.status_backend = find("status_backend", kStatus);
  layout.tick_io_s = find("tick_io_s", kTiming);
  layout.tick_compute_s = find("tick_compute_s", kTiming);
  if (!missing.empty())
    return Error{fmt::format("{}: no column '{}' (robot '{}')", file, missing, model.name)};
  return layout;
}

nlohmann::json columnUnits() {
  return nlohmann::json{
      {"t", "s"},
      {"q", "rad|m"},
      {"qd", "rad/s|m/s"},
      {"q_est", "rad|m"},
      {"qd_est", "rad/s|m/s"},
      {"ref", "rad|m"},
      {"tau", "N*m|N"},
      {"F_cmd", "N"},
      {"F", "N"},
      {"i_cmd", "A"},
      {"i", "A"},
      {"status_stack", "1"},
      {"status_backend", "1"},
      {"tick_io_s", "s"},
      {"tick_compute_s", "s"},
  };
}

}  // namespace softshape::runlog
