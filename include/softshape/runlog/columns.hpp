#pragma once
// The column vocabulary of a softshape run log, written down once (docs/log-format.md).
//
// Every name matches [A-Za-z0-9_]+ (numpy.genfromtxt(names=True) keeps it as is); names taken from
// the robot file are sanitised (any other character → '_', e.g. coordinate "S1.dx" → "S1_dx").
// Standard columns, in this order (<c> = each coordinate, <j> = each tendon, <m> = each motor):
//   t                          [s]           tick time
//   q_<c>, qd_<c>              [rad|m], [rad/s|m/s]  the backend's best knowledge of the state
//                                            (true state in simulation, the estimate on devices)
//   q_est_<c>, qd_est_<c>      [rad|m], [rad/s|m/s]  what the controller was given
//   ref_<c>                    [rad|m]       the full reference q̄
//   tau_<c>                    [N·m|N]       commanded generalised force (0 where unactuated)
//   F_cmd_<j>, F_<j>           [N]           commanded (allocated) and applied tension
//   i_cmd_<m>, i_<m>           [A]           commanded and measured motor current
//   status_stack, status_backend  [-]        integer status codes stored as numbers
//   tick_io_s, tick_compute_s  [s]           per-tick timing on real-time backends
// Values a backend does not have are NaN. Backend-specific extra columns may follow.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/model/model.hpp"
#include "softshape/runlog/table.hpp"

namespace softshape::runlog {

/// True when `name` is non-empty and every character is in [A-Za-z0-9_].
[[nodiscard]] bool isValidColumnName(std::string_view name) noexcept;
/// `name` with every character outside [A-Za-z0-9_] replaced by '_' ("" → "_").
[[nodiscard]] std::string sanitizeName(std::string_view name);

/// Sanitised identifiers used in column names: coordinates ("S1_dx"), tendons, motors.
[[nodiscard]] std::vector<std::string> coordinateIds(const Model& model);
[[nodiscard]] std::vector<std::string> tendonIds(const Model& model);
[[nodiscard]] std::vector<std::string> motorIds(const Model& model);

/// Column groups (bit flags) for findColumns().
enum ColumnGroup : unsigned {
  kTime = 1U << 0U,            ///< t
  kState = 1U << 1U,           ///< q_<c>, qd_<c>
  kEstimate = 1U << 2U,        ///< q_est_<c>, qd_est_<c>
  kReference = 1U << 3U,       ///< ref_<c>
  kTorque = 1U << 4U,          ///< tau_<c>
  kTensionCommand = 1U << 5U,  ///< F_cmd_<j>
  kTension = 1U << 6U,         ///< F_<j>
  kCurrentCommand = 1U << 7U,  ///< i_cmd_<m>
  kCurrent = 1U << 8U,         ///< i_<m>
  kStatus = 1U << 9U,          ///< status_stack, status_backend
  kTiming = 1U << 10U,         ///< tick_io_s, tick_compute_s
  kAllGroups = (1U << 11U) - 1U,
};

/// Column index of every standard column (−1 when absent from a table).
struct ColumnLayout {
  int t{-1};
  std::vector<int> q, qd, q_est, qd_est, ref, tau;  ///< per coordinate (nq)
  std::vector<int> f_cmd, f;                        ///< per tendon
  std::vector<int> i_cmd, i;                        ///< per motor
  int status_stack{-1}, status_backend{-1};
  int tick_io_s{-1}, tick_compute_s{-1};
};

/// The standard column names for `model`, in the documented order.
[[nodiscard]] std::vector<std::string> columnNames(const Model& model);
/// The layout of columnNames(model): the indices 0, 1, … in that order. Fails when two
/// sanitised names coincide (e.g. tendons "T.1" and "T_1").
[[nodiscard]] Expected<ColumnLayout> standardLayout(const Model& model);
/// A table with the standard columns for `model`, room for `rows` rows reserved.
[[nodiscard]] Expected<Table> makeTable(const Model& model, int rows);
/// Finds the standard columns in a read table. Every column of the groups in `required` must be
/// present, otherwise the Error names the missing column and `file`; the other groups' columns
/// are looked up too and left −1 when absent.
[[nodiscard]] Expected<ColumnLayout> findColumns(const Table& table,
                                                 const Model& model,
                                                 unsigned required,
                                                 const std::string& file);

/// Unit of each column group, keyed by the column prefix ("t", "q", "qd", "q_est", …): the
/// sidecar's "columns_units".
[[nodiscard]] nlohmann::json columnUnits();

}  // namespace softshape::runlog
