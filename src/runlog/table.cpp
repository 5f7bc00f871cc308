#include "softshape/runlog/table.hpp"

#include <algorithm>
#include <limits>

#include "softshape/core/assert.hpp"

namespace softshape::runlog {

int Table::column(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int Table::capacityRows() const noexcept {
  if (columns.empty()) return 0;
  return static_cast<int>(values.capacity() / columns.size());
}

void Table::reserve(int n) {
  SOFTSHAPE_DEMAND(n >= 0);
  values.reserve(static_cast<std::size_t>(n) * columns.size());
}

std::span<double> Table::appendRow() {
  const std::size_t nc = columns.size();
  const std::size_t end = static_cast<std::size_t>(rows + 1) * nc;
  if (values.size() < end) values.resize(end);  // within the capacity: no allocation
  ++rows;
  std::span<double> r = row(rows - 1);
  std::fill(r.begin(), r.end(), std::numeric_limits<double>::quiet_NaN());
  return r;
}

void Table::appendRow(std::span<const double> values_in) {
  SOFTSHAPE_DEMAND(values_in.size() == columns.size());
  std::span<double> r = appendRow();
  std::copy(values_in.begin(), values_in.end(), r.begin());
}

void Table::clearRows() noexcept {
  rows = 0;
  values.clear();
}

}  // namespace softshape::runlog
