#pragma once
// runlog::Table: the in-memory form of a softshape run log (docs/log-format.md). Row-major doubles
// under named columns; reserve() once at setup, then appendRow() per tick never allocates.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace softshape::runlog {

/// Row-major table of ticks. `values` may hold more than rows × columns.size() numbers (a table
/// preallocated for a whole run and filled in place); only the first `rows` rows are the log.
struct Table {
  std::vector<std::string> columns;
  std::vector<double> values;  ///< at least rows × columns.size()
  int rows{0};

  [[nodiscard]] int numColumns() const noexcept { return static_cast<int>(columns.size()); }
  [[nodiscard]] std::span<const double> row(int i) const noexcept {
    const auto nc = columns.size();
    return {values.data() + static_cast<std::size_t>(i) * nc, nc};
  }
  [[nodiscard]] std::span<double> row(int i) noexcept {
    const auto nc = columns.size();
    return {values.data() + static_cast<std::size_t>(i) * nc, nc};
  }
  /// Index of a named column, −1 if absent.
  [[nodiscard]] int column(std::string_view name) const noexcept;
  /// Value at (row, column).
  [[nodiscard]] double at(int r, int c) const noexcept {
    return values[static_cast<std::size_t>(r) * columns.size() + static_cast<std::size_t>(c)];
  }

  /// Rows that fit without allocating (set the columns first).
  [[nodiscard]] int capacityRows() const noexcept;
  /// Allocates room for `rows` rows of the current columns (setup time).
  void reserve(int rows);
  /// Appends a row of NaN and returns it for filling. Never allocates while rows < capacityRows().
  std::span<double> appendRow();
  /// Appends a copy of `row` (size numColumns()). Never allocates while rows < capacityRows().
  void appendRow(std::span<const double> row);
  /// Drops every row, keeps the columns and the capacity.
  void clearRows() noexcept;
};

}  // namespace softshape::runlog
