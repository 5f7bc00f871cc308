#include <algorithm>
#include <bit>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <gtest/gtest.h>
#include <limits>
#include <sstream>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "softshape/model/robot_file.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

#include "softshape_testing.hpp"
#include "temp_dir.hpp"

namespace softshape::runlog {
namespace {

namespace fs = std::filesystem;

/// A fresh, empty folder for one test, removed afterwards.
class TempDir : public softshape::testing::TempDir {
 public:
  TempDir() : softshape::testing::TempDir("runlog") {}
};

Table specialTable() {
  Table t;
  t.columns = {"t", "a", "b_2", "C"};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> rows = {
      {0.0, nan, 1e-300, -0.0},
      {0.01, 0.1 + 0.2, 1.0 / 3.0, 123456789.12345678},
      {0.02, std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(), -inf},
      {0.03, inf, -1.2345678901234567e-5, std::numeric_limits<double>::min()},
  };
  t.reserve(static_cast<int>(rows.size()));
  for (const auto& r : rows) t.appendRow(r);
  return t;
}

void expectSameBits(const Table& a, const Table& b) {
  ASSERT_EQ(a.columns, b.columns);
  ASSERT_EQ(a.rows, b.rows);
  for (int r = 0; r < a.rows; ++r) {
    for (int c = 0; c < a.numColumns(); ++c) {
      const double x = a.at(r, c);
      const double y = b.at(r, c);
      if (std::isnan(x)) {
        EXPECT_TRUE(std::isnan(y)) << "row " << r << " column " << c;
      } else {
        EXPECT_EQ(std::bit_cast<std::uint64_t>(x), std::bit_cast<std::uint64_t>(y))
            << "row " << r << " column " << c << ": " << x << " vs " << y;
      }
    }
  }
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(RunlogTable, AppendingToAReservedTableDoesNotAllocate) {
  Table t;
  t.columns = {"t", "x", "y"};
  t.reserve(100);
  EXPECT_EQ(t.capacityRows(), 100);
  const std::vector<double> row{1.0, 2.0, 3.0};
  {
    softshape::testing::AllocationCounter counter;
    for (int i = 0; i < 50; ++i) t.appendRow(row);
    for (int i = 0; i < 50; ++i) t.appendRow()[0] = static_cast<double>(i);
    EXPECT_EQ(counter.count(), 0U);
  }
  EXPECT_EQ(t.rows, 100);
  EXPECT_EQ(t.at(10, 2), 3.0);
  EXPECT_EQ(t.at(60, 0), 10.0);
  EXPECT_TRUE(std::isnan(t.at(60, 1)));  // appendRow() starts a row as NaN
  EXPECT_EQ(t.column("y"), 2);
  EXPECT_EQ(t.column("z"), -1);
  t.clearRows();
  EXPECT_EQ(t.rows, 0);
  EXPECT_EQ(t.capacityRows(), 100);
}

TEST(RunlogWrite, RoundTripIsBitForBit) {
  TempDir dir;
  const Table t = specialTable();
  const std::string path = dir.file("run.csv");
  ASSERT_TRUE(writeLog(path, t, {})) << writeLog(path, t, {}).message();
  auto back = readLog(path);
  ASSERT_TRUE(back) << back.error().message;
  expectSameBits(t, back->table);
  EXPECT_FALSE(back->legacy);
  EXPECT_EQ(back->path, path);
  // Plain CSV: the header first, NaN as "nan", -0.0 kept, %.17g digits.
  const std::string text = readText(path);
  EXPECT_EQ(text.rfind("t,a,b_2,C\n0,nan,1e-300,-0\n", 0), 0U) << text;
  EXPECT_NE(text.find("0.30000000000000004"), std::string::npos);
}

TEST(RunlogWrite, AStreamedLogIsTheSameTextAsAWrittenOne) {
  // headerLine + writeRow per row (a rig's log thread) give the bytes writeLog gives, also for a
  // negative NaN, which printf alone would write as "-nan".
  TempDir dir;
  Table t = specialTable();
  t.values[1] = -std::numeric_limits<double>::quiet_NaN();
  const std::string atomic = dir.file("atomic.csv");
  ASSERT_TRUE(writeLog(atomic, t, {}));
  const std::string streamed = dir.file("streamed.csv");
  std::FILE* f = std::fopen(streamed.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs(headerLine(t.columns).c_str(), f);
  for (int r = 0; r < t.rows; ++r) ASSERT_TRUE(writeRow(f, t.row(r)));
  std::fclose(f);
  EXPECT_EQ(readText(streamed), readText(atomic));
  EXPECT_EQ(readText(streamed).find("-nan"), std::string::npos);
  std::FILE* full = std::fopen("/dev/full", "w");
  if (full != nullptr) {
    std::setvbuf(full, nullptr, _IONBF, 0);  // unbuffered: the write itself fails
    EXPECT_FALSE(writeRow(full, t.row(0)));
    std::fclose(full);
  }
}

TEST(RunlogWrite, OnlyTheFirstRowsOfAPreallocatedTableAreWritten) {
  TempDir dir;
  Table t;
  t.columns = {"t"};
  t.values.assign(10, 7.0);
  t.rows = 2;
  ASSERT_TRUE(writeLog(dir.file("a.csv"), t, {}));
  auto back = readLog(dir.file("a.csv"));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->table.rows, 2);
}

TEST(RunlogWrite, SidecarRoundTrip) {
  TempDir dir;
  const std::string path = dir.file("run.csv");
  nlohmann::json meta = {{"robot", "sv1"},
                         {"backend", "sim"},
                         {"path", "stack"},
                         {"seed", kMaxSeed},
                         {"gains", {{"kp", {1.5, 2.0}}}},
                         {"rtol", 1e-6}};
  ASSERT_TRUE(writeLog(path, specialTable(), meta));
  ASSERT_TRUE(fs::exists(sidecarPath(path)));
  EXPECT_EQ(sidecarPath(path), path + ".json");
  auto back = readLog(path);
  ASSERT_TRUE(back) << back.error().message;
  const auto& m = back->metadata;
  EXPECT_EQ(m["format"], "softshape-log");
  EXPECT_EQ(m["format_version"], 1);
  EXPECT_EQ(m["version"], softwareVersion());
  EXPECT_EQ(m["git_hash"], softwareGitHash());
  EXPECT_EQ(m["columns_units"]["F"], "N");
  EXPECT_EQ(m["robot"], "sv1");
  EXPECT_EQ(m["path"], "stack");
  EXPECT_EQ(m["seed"].get<std::uint64_t>(), kMaxSeed);
  EXPECT_EQ(m["gains"]["kp"][0], 1.5);
  EXPECT_EQ(m["rtol"], 1e-6);
  // Nothing but the header and numbers in the CSV.
  EXPECT_EQ(readText(path).find('#'), std::string::npos);

  // Without a sidecar the metadata is empty.
  fs::remove(sidecarPath(path));
  back = readLog(path);
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->metadata.is_object());
  EXPECT_TRUE(back->metadata.empty());
}

TEST(RunlogWrite, SeedsAbove53BitsAreRejected) {
  TempDir dir;
  const std::string path = dir.file("run.csv");
  for (const nlohmann::json& seed :
       {nlohmann::json(kMaxSeed + 1), nlohmann::json(-1), nlohmann::json(0.5)}) {
    const Status s = writeLog(path, specialTable(), {{"seed", seed}});
    ASSERT_FALSE(s) << seed;
    EXPECT_NE(s.message().find("seed"), std::string::npos) << s.message();
  }
  EXPECT_TRUE(dir.entries().empty());
  EXPECT_TRUE(writeLog(path, specialTable(), {{"seed", 0}}));
  EXPECT_FALSE(writeLog(path, specialTable(), {{"format", "other"}}));
  EXPECT_FALSE(writeLog(path, specialTable(), {{"format_version", 2}}));
  EXPECT_FALSE(writeLog(path, specialTable(), nlohmann::json::array()));
}

TEST(RunlogColumns, NamesAreSanitised) {
  EXPECT_EQ(sanitizeName("S1.dx"), "S1_dx");
  EXPECT_EQ(sanitizeName("tip tendon-2/ä"), "tip_tendon_2___");
  EXPECT_EQ(sanitizeName(""), "_");
  EXPECT_TRUE(isValidColumnName("F_cmd_T1"));
  EXPECT_FALSE(isValidColumnName("S1.dx"));
  EXPECT_FALSE(isValidColumnName(""));
  Table t = specialTable();
  t.columns[1] = "S1.dx";
  TempDir dir;
  const Status s = writeLog(dir.file("x.csv"), t, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("S1.dx"), std::string::npos) << s.message();
  t.columns[1] = "t";
  EXPECT_FALSE(writeLog(dir.file("x.csv"), t, {}));  // duplicate
  EXPECT_TRUE(dir.entries().empty());
}

TEST(RunlogColumns, StandardVocabularyOfARobot) {
  const Model model = buildModel(loadRobot("sv1").value()).value();
  const auto names = columnNames(model);
  for (const auto& n : names) EXPECT_TRUE(isValidColumnName(n)) << n;
  ASSERT_EQ(names.size(), 1U + 6U * 3U + 2U * 4U + 2U * 4U + 4U);
  EXPECT_EQ(names[0], "t");
  EXPECT_EQ(names[1], "q_S1_dx");
  EXPECT_EQ(names[4], "qd_S1_dx");
  EXPECT_EQ(names[7], "q_est_S1_dx");
  EXPECT_EQ(names[10], "qd_est_S1_dx");
  EXPECT_EQ(names[13], "ref_S1_dx");
  EXPECT_EQ(names[16], "tau_S1_dx");
  EXPECT_EQ(names[19], "F_cmd_T1");
  EXPECT_EQ(names[23], "F_T1");
  EXPECT_EQ(names[27], "i_cmd_M1");
  EXPECT_EQ(names[31], "i_M1");
  EXPECT_EQ(names[35], "status_stack");
  EXPECT_EQ(names.back(), "tick_compute_s");
  auto layout = standardLayout(model);
  ASSERT_TRUE(layout) << layout.error().message;
  EXPECT_EQ(layout->tau[2], 18);
  EXPECT_EQ(layout->tick_io_s, 37);

  // Lookup in a read table: the Error names the missing column and the file.
  auto table = makeTable(model, 1);
  ASSERT_TRUE(table);
  table->columns.erase(table->columns.begin() + 5);  // qd_S1_dy
  auto found = findColumns(*table, model, kTime | kState, "run.csv");
  ASSERT_FALSE(found);
  EXPECT_NE(found.error().message.find("run.csv"), std::string::npos) << found.error().message;
  EXPECT_NE(found.error().message.find("'qd_S1_dy'"), std::string::npos) << found.error().message;
  found = findColumns(*table, model, kTime | kTension, "run.csv");
  ASSERT_TRUE(found);
  EXPECT_EQ(found->qd[1], -1);
  EXPECT_EQ(found->f[0], 22);

  // Two robot names that sanitise alike are refused.
  RobotDescription d = loadRobot("sv1").value();
  d.tendons[1].name = "T.1";
  d.tendons[0].name = "T_1";
  const auto clash = buildModel(d);
  if (clash) {
    auto l = standardLayout(*clash);
    ASSERT_FALSE(l);
    EXPECT_NE(l.error().message.find("T_1"), std::string::npos) << l.error().message;
  }
}

struct Rejection {
  std::string text;
  std::string where;  ///< expected "name:line:col:" prefix
  std::string what;   ///< expected part of the message
};

TEST(RunlogRead, StrictParserRejectsWithLineAndColumn) {
  const std::vector<Rejection> cases = {
      {"a,b\n1,2\n3\n", "x.csv:3:2:", "1 values, expected 2"},
      {"a,b\n1,2,3\n", "x.csv:2:5:", "more values"},
      {"a,b\n1,x\n", "x.csv:2:3:", "column 'b': 'x' is not a number"},
      {"a,b\n1, 2\n", "x.csv:2:3:", "not a number"},
      {"a,b\n1,2e\n", "x.csv:2:3:", "not a number"},
      {"a,b\n1,\n", "x.csv:2:3:", "not a number"},
      {"a,a\n", "x.csv:1:3:", "appears twice"},
      {"a,,b\n", "x.csv:1:3:", "empty column name"},
      {"a\n1\n\n2\n", "x.csv:3:1:", "empty line"},
      {"", "x.csv:1:1:", "no header row"},
      {"# {broken\nt\n", "x.csv:1:3:", "JSON object"},
  };
  for (const auto& c : cases) {
    auto r = parseCsv(c.text, "x.csv");
    ASSERT_FALSE(r) << c.text;
    EXPECT_EQ(r.error().message.rfind(c.where, 0), 0U) << r.error().message;
    EXPECT_NE(r.error().message.find(c.what), std::string::npos) << r.error().message;
  }
  // Accepted: nan, inf, CRLF line ends, no final newline, a header only.
  auto ok = parseCsv("a,b\r\n1,nan\r\n-inf,inf", "y.csv");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->rows, 2);
  EXPECT_TRUE(std::isnan(ok->at(0, 1)));
  EXPECT_EQ(ok->at(1, 0), -std::numeric_limits<double>::infinity());
  auto header_only = parseCsv("t,x\n", "z.csv");
  ASSERT_TRUE(header_only);
  EXPECT_EQ(header_only->rows, 0);
  EXPECT_EQ(header_only->numColumns(), 2);
}

TEST(RunlogRead, ErrorsNameTheFile) {
  TempDir dir;
  const std::string path = dir.file("bad.csv");
  std::ofstream(path) << "t,x\n0,1\n0.1,oops\n";
  auto r = readLog(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message.rfind(path + ":3:5:", 0), 0U) << r.error().message;
  auto missing = readLog(dir.file("none.csv"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("none.csv"), std::string::npos);
  // A broken sidecar is an error too.
  std::ofstream(dir.file("ok.csv")) << "t\n0\n";
  std::ofstream(dir.file("ok.csv.json")) << "{not json";
  auto side = readLog(dir.file("ok.csv"));
  ASSERT_FALSE(side);
  EXPECT_NE(side.error().message.find("ok.csv.json"), std::string::npos) << side.error().message;
}

TEST(RunlogRead, ReadsTheOldFormat) {
  TempDir dir;
  const std::string path = dir.file("old.csv");
  std::ofstream(path) << "# {\"robot\":\"sv1\",\"integrator\":\"sdirk\",\"seed\":42}\n"
                         "t,S1.dx,d_S1.dx,F1\n0,0.5,-0,1e-300\n0.01,0.25,nan,2\n";
  auto r = readLog(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->legacy);
  EXPECT_EQ(r->metadata["robot"], "sv1");
  EXPECT_EQ(r->metadata["seed"], 42);
  EXPECT_EQ(r->table.columns, (std::vector<std::string>{"t", "S1.dx", "d_S1.dx", "F1"}));
  ASSERT_EQ(r->table.rows, 2);
  EXPECT_EQ(r->table.at(0, 3), 1e-300);
  EXPECT_TRUE(std::signbit(r->table.at(0, 2)));
  EXPECT_TRUE(std::isnan(r->table.at(1, 2)));
}

TEST(RunlogWriteFailure, DevFullIsReportedAndLeftAlone) {
  // The target /dev/full is refused (not a regular file) and stays a device.
  const Status s = writeLog("/dev/full", specialTable(), {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("/dev/full"), std::string::npos) << s.message();
  struct stat st {};
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_FALSE(fs::exists("/dev/.full.tmp"));
  // Writing the CSV into /dev/full fails with the OS error.
  std::FILE* f = std::fopen("/dev/full", "w");
  ASSERT_NE(f, nullptr);
  const Status w = writeCsv(f, specialTable(), "/dev/full");
  std::fclose(f);
  ASSERT_FALSE(w);
  EXPECT_NE(w.message().find(std::strerror(ENOSPC)), std::string::npos) << w.message();
}

TEST(RunlogWriteFailure, AFailingWriteLeavesNoFileAndKeepsTheOldOne) {
  TempDir dir;
  const std::string path = dir.file("run.csv");
  Table small;
  small.columns = {"t"};
  small.appendRow(std::vector<double>{1.0});
  ASSERT_TRUE(writeLog(path, small, {{"robot", "old"}}));
  const std::string before = readText(path);

  // A file-size limit makes the write fail (EFBIG) half way.
  Table big;
  big.columns = {"t", "x"};
  big.reserve(20000);
  for (int i = 0; i < 20000; ++i) big.appendRow(std::vector<double>{0.1 * i, 1.0 / (i + 1)});
  rlimit old_limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  auto* old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limit = old_limit;
  limit.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limit), 0);
  const Status s = writeLog(path, big, {{"robot", "new"}});
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old_limit), 0);
  std::signal(SIGXFSZ, old_handler);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(std::strerror(EFBIG)), std::string::npos) << s.message();
  // No temporary left, the old log and sidecar untouched.
  auto entries = dir.entries();
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{"run.csv", "run.csv.json"}));
  EXPECT_EQ(readText(path), before);
  EXPECT_EQ(readLog(path)->metadata["robot"], "old");
}

TEST(RunlogWriteFailure, UnwritableFolder) {
  for (const std::string& path : {std::string("/proc/softshape_runlog_test.csv"),
                                  std::string("/nonexistent_softshape_dir/run.csv")}) {
    const Status s = writeLog(path, specialTable(), {});
    ASSERT_FALSE(s) << path;
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
    EXPECT_FALSE(fs::exists(path));
  }
}

TEST(RunlogWriteFailure, ReadOnlyFolder) {
  TempDir dir;
  fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(dir.path().c_str(), W_OK) == 0) {
    GTEST_SKIP() << "running with permission to write a read-only folder (root)";
  }
  const Status s = writeLog(dir.file("run.csv"), specialTable(), {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(std::strerror(EACCES)), std::string::npos) << s.message();
  EXPECT_TRUE(dir.entries().empty());
}

// A message quotes at most 40 characters of a bad field, however long the field is.
TEST(RunlogRead, QuotesAShortExcerptOfBadInput) {
  TempDir dir;
  const std::string path = dir.file("long.csv");
  {
    std::ofstream out(path);
    out << "t,x\n0,1\n1," << std::string(100000, 'x') << "\n";
  }
  auto r = readLog(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path + ":3:3: column 'x': '" + std::string(40, 'x') +
                                   "…' is not a number"),
            std::string::npos)
      << r.error().message.substr(0, 200);
  EXPECT_LT(r.error().message.size(), 200U);
}

// Bounded reads: a device, a pipe or a folder is refused before anything is read (/dev/zero would
// never end), and so is a file beyond kMaxLogBytes (a sparse file: nothing is written to disk).
TEST(RunlogRead, RefusesWhatIsNotARegularFileOrTooLarge) {
  for (const std::string& path : {std::string("/dev/zero"), std::string("/proc")}) {
    auto r = readLog(path);
    ASSERT_FALSE(r) << path;
    EXPECT_NE(r.error().message.find(path + ": cannot read the log: not a regular file"),
              std::string::npos)
        << r.error().message;
  }
  TempDir dir;
  const std::string big = dir.file("big.csv");
  {
    std::ofstream out(big);
    out << "t\n0\n";
  }
  fs::resize_file(big, kMaxLogBytes + 1);
  auto r = readLog(big);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(fmt::format(
                "{} bytes exceed the limit of {} bytes", kMaxLogBytes + 1, kMaxLogBytes)),
            std::string::npos)
      << r.error().message;
  // A sidecar beyond its limit is refused the same way, naming the sidecar.
  const std::string small = dir.file("small.csv");
  ASSERT_TRUE(writeLog(small, specialTable(), {}));
  fs::resize_file(sidecarPath(small), kMaxSidecarBytes + 1);
  auto side = readLog(small);
  ASSERT_FALSE(side);
  EXPECT_NE(side.error().message.find(sidecarPath(small) + ": "), std::string::npos)
      << side.error().message;
}

}  // namespace
}  // namespace softshape::runlog
