// Writes the log that tests/runlog/test_log_python.py reads: the standard columns of the built-in
// robot sv1, 50 rows, value(r, c) = r + c / 1000 except t = r · 0.01 and row 3's special values.
#include <cstdio>
#include <limits>

#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

int main(int argc, char** argv) {
  using namespace softshape;
  if (argc != 2) {
    std::fprintf(stderr, "usage: runlog_write_sample <log.csv>\n");
    return 2;
  }
  auto model = buildModel(loadRobot("sv1").value());
  if (!model) {
    std::fprintf(stderr, "%s\n", model.error().message.c_str());
    return 1;
  }
  auto table = runlog::makeTable(*model, 50);
  if (!table) {
    std::fprintf(stderr, "%s\n", table.error().message.c_str());
    return 1;
  }
  for (int r = 0; r < 50; ++r) {
    auto row = table->appendRow();
    for (std::size_t c = 0; c < row.size(); ++c)
      row[c] = static_cast<double>(r) + static_cast<double>(c) / 1000.0;
    row[0] = static_cast<double>(r) * 0.01;
  }
  auto row3 = table->row(3);
  row3[1] = std::numeric_limits<double>::quiet_NaN();
  row3[2] = 1e-300;
  row3[3] = -0.0;
  row3[4] = 0.1 + 0.2;
  nlohmann::json meta = {{"robot", "sv1"}, {"backend", "sim"}, {"seed", runlog::kMaxSeed}};
  if (auto s = runlog::writeLog(argv[1], *table, meta); !s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  return 0;
}
