// softshape_fuzz: mutates valid inputs of every kind the project reads and feeds them to the
// parsers in process, counting what each does with them.
//
//   softshape_fuzz [--kind robot|spec|rig|log|gains|dxl|bno055|all] [--count N] [--seed S]
//                  [--index I] [--show]
//
// Input i of a kind is a pure function of (kind, seed, i): `--index I --show` prints it again, so
// any finding can be reproduced alone. Outcomes per kind:
//   accepted        the parser returned a value, and the value passed the kind's sanity checks
//   refused         the parser returned an error with context (file:line:col for YAML and logs)
//   nonsense        accepted, but the value fails a sanity check (non-finite or out-of-range)
//   no context      refused with a message line that does not say where, or longer than 600 chars
//   exception       an exception escaped the parser
//   slow            one input took more than 2 s (a hang in the making)
// Crashes are left to the process (and to ASan/UBSan in the sanitizer build): the run dies.
// The exit status is 1 when any count but accepted/refused is non-zero.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "softshape/control/controller.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/hw/bno055/bno055_protocol.hpp"
#include "softshape/hw/dynamixel/dynamixel_protocol.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"
#include "softshape/model/robot_file.hpp"
#include "softshape/rig/rig_config.hpp"
#include "softshape/runlog/log.hpp"

namespace {

using namespace softshape;

enum class Outcome { kAccepted, kRefused, kNonsense, kNoContext, kException, kSlow };
constexpr int kOutcomes = 6;
const char* kOutcomeNames[kOutcomes] = {
    "accepted", "refused", "nonsense", "no context", "exception", "slow"};

struct Verdict {
  Outcome outcome{Outcome::kAccepted};
  std::string detail;
};

std::string readSource(const std::string& relative) {
  const char* root = std::getenv("SOFTSHAPE_SOURCE_DIR");
  std::ifstream in(std::string(root != nullptr ? root : ".") + "/" + relative, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ------------------------------------------------------------------------------------------------
// Mutations.

const std::vector<std::string> kInterestingValues = {"1e308",
                                                     "-1",
                                                     "nan",
                                                     ".nan",
                                                     ".inf",
                                                     "-.inf",
                                                     "0x10",
                                                     "1e-30",
                                                     "-0",
                                                     "0",
                                                     "99999999999999999999",
                                                     "1.0000001",
                                                     "2.5",
                                                     "",
                                                     "~",
                                                     "null",
                                                     "[]",
                                                     "{}",
                                                     "1e9",
                                                     "300",
                                                     "-300",
                                                     "4294967296",
                                                     "1 m",
                                                     "1 kg",
                                                     "5 Pa",
                                                     "1e200 m",
                                                     "\"x\"",
                                                     "*a",
                                                     "&a 1",
                                                     "!!str 1"};
const std::string kInterestingChars = ":-[]{},\n #&*!\"'\t|>%@`\\";

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

  std::string text(std::string s, const std::vector<std::string>& corpus) {
    const std::size_t rounds = 1 + below(4);
    for (std::size_t r = 0; r < rounds; ++r) s = once(std::move(s), corpus);
    return s;
  }

  std::vector<std::uint8_t> bytes(std::vector<std::uint8_t> b) {
    const std::size_t rounds = 1 + below(3);
    for (std::size_t r = 0; r < rounds; ++r) {
      switch (below(6)) {
        case 0:  // flip a bit
          if (!b.empty()) b[below(b.size())] ^= static_cast<std::uint8_t>(1u << below(8));
          break;
        case 1:  // random byte
          if (!b.empty()) b[below(b.size())] = static_cast<std::uint8_t>(below(256));
          break;
        case 2:  // insert
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(below(b.size() + 1)),
                   static_cast<std::uint8_t>(below(256)));
          break;
        case 3:  // delete
          if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(below(b.size())));
          break;
        case 4:  // truncate
          b.resize(below(b.size() + 1));
          break;
        default:  // a header in the middle, or the stuffing byte
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(below(b.size() + 1)),
                   {0xFF, 0xFF, static_cast<std::uint8_t>(below(2) == 0 ? 0xFD : 0xBB)});
          break;
      }
    }
    return b;
  }

 private:
  std::string once(std::string s, const std::vector<std::string>& corpus) {
    switch (below(9)) {
      case 0:  // flip a byte
        if (!s.empty()) s[below(s.size())] = static_cast<char>(below(256));
        break;
      case 1:  // insert a YAML/CSV metacharacter
        s.insert(below(s.size() + 1), 1, kInterestingChars[below(kInterestingChars.size())]);
        break;
      case 2: {  // delete a span
        if (s.empty()) break;
        const std::size_t at = below(s.size());
        s.erase(at, 1 + below(std::min<std::size_t>(16, s.size() - at)));
        break;
      }
      case 3: {  // duplicate a line (duplicate keys)
        const auto lines = split(s);
        if (lines.empty()) break;
        const std::size_t i = below(lines.size());
        s = join(lines, i, lines[i]);
        break;
      }
      case 4:
      case 5: {  // replace a number or a word with an interesting value
        const auto spans = tokens(s);
        if (spans.empty()) break;
        const auto [at, len] = spans[below(spans.size())];
        s.replace(at, len, kInterestingValues[below(kInterestingValues.size())]);
        break;
      }
      case 6:  // truncate
        s.resize(below(s.size() + 1));
        break;
      case 7: {  // swap two lines
        auto lines = split(s);
        if (lines.size() < 2) break;
        std::swap(lines[below(lines.size())], lines[below(lines.size())]);
        s = join(lines, lines.size(), {});
        break;
      }
      default: {  // a line of another input of the same kind
        const std::string& other = corpus[below(corpus.size())];
        const auto from = split(other);
        auto lines = split(s);
        if (from.empty()) break;
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(below(lines.size() + 1)),
                     from[below(from.size())]);
        s = join(lines, lines.size(), {});
        break;
      }
    }
    return s;
  }

  /// Numbers ([-+]digit[0-9.eE+-]*) and lower-case words of `s`: (position, length).
  static std::vector<std::pair<std::size_t, std::size_t>> tokens(const std::string& s) {
    std::vector<std::pair<std::size_t, std::size_t>> spans;
    const auto digit = [](char c) { return c >= '0' && c <= '9'; };
    const auto word = [](char c) { return (c >= 'a' && c <= 'z') || c == '_'; };
    std::size_t i = 0;
    while (i < s.size()) {
      const bool sign = (s[i] == '-' || s[i] == '+') && i + 1 < s.size() && digit(s[i + 1]);
      if (digit(s[i]) || sign) {
        std::size_t j = i + 1;
        while (j < s.size() && (digit(s[j]) || s[j] == '.' || s[j] == 'e' || s[j] == 'E' ||
                                s[j] == '+' || s[j] == '-'))
          ++j;
        spans.emplace_back(i, j - i);
        i = j;
      } else if (word(s[i]) && (i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1])))) {
        std::size_t j = i + 1;
        while (j < s.size() && word(s[j])) ++j;
        spans.emplace_back(i, j - i);
        i = j;
      } else {
        ++i;
      }
    }
    return spans;
  }

  static std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> lines;
    std::string line;
    std::istringstream in(s);
    while (std::getline(in, line)) lines.push_back(line);
    return lines;
  }
  /// The lines joined with '\n', with `extra` inserted after line `after` (none when past the end).
  static std::string join(const std::vector<std::string>& lines,
                          std::size_t after,
                          const std::string& extra) {
    std::string out;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      out += lines[i] + '\n';
      if (i == after) out += extra + '\n';
    }
    return out;
  }

  std::mt19937_64 rng_;
};

// ------------------------------------------------------------------------------------------------
// Checks.

/// True when `line` holds "fuzz.yaml:<line>:<col>: " (or fuzz.csv), or is the reader's summary
/// line "fuzz.yaml: ... and <n> more problems".
bool hasPosition(const std::string& line) {
  if (line.rfind("fuzz.yaml: ... and ", 0) == 0 && line.ends_with(" more problems")) return true;
  for (const char* file : {"fuzz.yaml:", "fuzz.csv:"}) {
    for (std::size_t at = line.find(file); at != std::string::npos; at = line.find(file, at + 1)) {
      std::size_t i = at + std::strlen(file);
      bool ok = true;
      for (int field = 0; field < 2 && ok; ++field) {
        const std::size_t start = i;
        while (i < line.size() && line[i] >= '0' && line[i] <= '9') ++i;
        ok = i > start && i < line.size() && line[i] == ':';
        ++i;
      }
      if (ok && i < line.size() && line[i] == ' ') return true;
    }
  }
  return false;
}

/// Longest line of an error message (one problem per line; a quoted excerpt is short).
constexpr std::size_t kMaxLine = 600;

/// A refusal: every line with a file:line:col position (when `positioned`) and of bounded
/// length.
Verdict refusal(const std::string& message, bool positioned) {
  if (message.empty()) return {Outcome::kNoContext, "empty message"};
  std::istringstream lines(message);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.size() > kMaxLine)
      return {Outcome::kNoContext,
              "a message line of " + std::to_string(line.size()) + " characters"};
    if (positioned && !hasPosition(line)) return {Outcome::kNoContext, line};
  }
  return {Outcome::kRefused, {}};
}

bool finite(const VectorX& v) {
  return v.allFinite();
}

Verdict checkRobot(const std::string& text) {
  auto description = parseRobotYaml(text, "fuzz.yaml");
  if (!description) return refusal(description.error().message, true);
  auto model = buildModel(*description);
  if (!model) return refusal(model.error().message, false);
  // What a Model promises: finite positive geometry and material, SPD mass matrix at rest.
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  for (const auto& s : model->segments)
    if (!(positive(s.rest_length) && positive(s.radius) && positive(s.mass) &&
          s.stiffness.allFinite() && s.damping.allFinite()))
      return {Outcome::kNonsense, "segment " + s.name + ": non-positive or non-finite parameter"};
  if (!finite(model->stiffness) || !finite(model->damping) || (model->stiffness.array() < 0).any())
    return {Outcome::kNonsense, "stiffness or damping not finite / negative"};
  Data data(*model);
  const VectorX q = VectorX::Zero(model->nq);
  computeDynamicsTerms(*model, data, q, q);
  if (!data.M.allFinite() || !data.G.allFinite())
    return {Outcome::kNonsense, "M or G not finite at q = 0"};
  const Eigen::LLT<MatrixX> llt(data.M);
  if (llt.info() != Eigen::Success) return {Outcome::kNonsense, "M not positive definite at q = 0"};
  return {};
}

Verdict checkSpec(const std::string& text) {
  auto spec = experiment::parseExperimentYaml(text, "fuzz.yaml");
  if (!spec) return refusal(spec.error().message, true);
  if (!(std::isfinite(spec->duration) && spec->duration > 0.0 && spec->duration <= 1e6))
    return {Outcome::kNonsense, "duration " + std::to_string(spec->duration)};
  if (!(std::isfinite(spec->control_rate) && spec->control_rate > 0.0))
    return {Outcome::kNonsense, "control rate " + std::to_string(spec->control_rate)};
  for (const auto& sp : spec->reference)
    if (!finite(sp.target) || !std::isfinite(sp.time))
      return {Outcome::kNonsense, "non-finite set-point"};
  for (const double t : spec->snapshot_times)
    if (!(t >= 0.0 && t <= spec->duration)) return {Outcome::kNonsense, "snapshot outside the run"};
  for (const auto& c : spec->controllers)
    if (!finite(c.kp) || !finite(c.kd) || !finite(c.ki))
      return {Outcome::kNonsense, "non-finite gain of " + c.label};
  return {};
}

Verdict checkRig(const std::string& text, const Model& model) {
  auto rig = rig::parseRigYaml(text, model, "fuzz.yaml");
  if (!rig) return refusal(rig.error().message, true);
  if (!(rig->rate_hz >= 1.0 && rig->rate_hz <= 1000.0))
    return {Outcome::kNonsense, "rate " + std::to_string(rig->rate_hz)};
  if (rig->sched_fifo_priority < 0 || rig->sched_fifo_priority > 99)
    return {Outcome::kNonsense, "priority " + std::to_string(rig->sched_fifo_priority)};
  return {};
}

Verdict checkLog(const std::string& text) {
  nlohmann::json legacy;
  auto table = runlog::parseCsv(text, "fuzz.csv", &legacy);
  if (!table) return refusal(table.error().message, true);
  if (table->values.size() !=
      static_cast<std::size_t>(table->rows) * static_cast<std::size_t>(table->numColumns()))
    return {Outcome::kNonsense, "values do not fill rows × columns"};
  return {};
}

Verdict checkGains(const std::string& text, const Model& model) {
  control::ControllerConfig config;
  config.law = control::ControlLaw::kPidPlus;
  if (auto s = control::parseGains(text, config); !s) return refusal(s.message(), false);
  auto params = control::makeControllerParams(model, config);
  if (!params) return refusal(params.error().message, false);
  if (!finite(params->kp) || !finite(params->kd) || !finite(params->ki) ||
      (params->kp.array() < 0).any() || (params->kd.array() < 0).any())
    return {Outcome::kNonsense, "gains accepted that are negative or not finite"};
  return {};
}

Verdict checkDynamixel(const std::vector<std::uint8_t>& bytes) {
  std::array<std::uint8_t, 1100> params{};
  bool any = false;
  for (const bool status : {true, false}) {
    const auto d =
        status ? hw::dxl::decodeStatus(bytes, params) : hw::dxl::decodeInstruction(bytes, params);
    if (d.ok() && (d.wire_size > bytes.size() || d.param_count > params.size()))
      return {Outcome::kNonsense, "decoded frame larger than its input or buffer"};
    any = any || d.ok();
  }
  if (hw::dxl::findHeader(bytes) > bytes.size()) return {Outcome::kNonsense, "header past the end"};
  return {any ? Outcome::kAccepted : Outcome::kRefused, {}};
}

Verdict checkBno055(const std::vector<std::uint8_t>& bytes, std::size_t requested) {
  const auto r = hw::bno055::decodeReadReply(bytes, requested);
  if (r.kind == hw::bno055::ReplyKind::kData &&
      (r.data.size() != requested || r.frame_size > bytes.size()))
    return {Outcome::kNonsense, "data reply of another length than requested, or past the input"};
  const auto w = hw::bno055::decodeWriteReply(bytes);
  if (w.kind == hw::bno055::ReplyKind::kStatus && w.frame_size > bytes.size())
    return {Outcome::kNonsense, "status frame past the input"};
  const bool any = r.kind == hw::bno055::ReplyKind::kData ||
                   r.kind == hw::bno055::ReplyKind::kStatus ||
                   w.kind == hw::bno055::ReplyKind::kStatus;
  return {any ? Outcome::kAccepted : Outcome::kRefused, {}};
}

// ------------------------------------------------------------------------------------------------
// Seeds.

std::vector<std::string> textSeeds(const std::string& kind) {
  if (kind == "robot") return {readSource("robots/sv1.yaml"), readSource("robots/sv2.yaml")};
  if (kind == "spec") {
    std::vector<std::string> v;
    for (const char* f : {"experiments/m1_si.yaml",
                          "experiments/m2_mg.yaml",
                          "experiments/m1_vp.yaml",
                          "experiments/m2_vsmallp.yaml",
                          "experiments/m2_m3d.yaml"})
      v.push_back(readSource(f));
    return v;
  }
  if (kind == "rig") return {readSource("config/rig.example.yaml")};
  if (kind == "log") {
    return {"t,q_S1_dx,qd_S1_dx\n0,0.1,0\n0.01,0.11,nan\n0.02,0.12,-inf\n",
            "# {\"robot\": \"sv1\"}\nt,x\n0,1\n1,2\r\n",
            "t,a,b,c\n0,1e-300,1e300,-0\n1,2,3,4"};
  }
  if (kind == "gains")
    return {"kp=1.5,kd=0.6,ki=0.2", "kp=15:15:200,kd=1,ki=11,p=2", "kp = 3 , kd = 0"};
  return {};
}

std::vector<std::vector<std::uint8_t>> dynamixelSeeds() {
  namespace dxl = hw::dxl;
  std::vector<std::vector<std::uint8_t>> v;
  std::array<std::uint8_t, 256> out{};
  const auto add = [&](std::size_t n) {
    v.emplace_back(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  };
  add(dxl::encodePing(1, out));
  add(dxl::encodeRead(2, 132, 4, out));
  const std::array<std::uint8_t, 4> data{0xFF, 0xFF, 0xFD, 0x00};
  add(dxl::encodeWrite(3, 116, data, out));
  dxl::PacketWriter status(out, 1, 0x55);
  status.put8(0).putBytes(data).put32(0x12345678);
  add(status.finish());
  return v;
}

std::vector<std::vector<std::uint8_t>> bno055Seeds() {
  return {{0xBB, 0x08, 1, 2, 3, 4, 5, 6, 7, 8}, {0xEE, 0x01}, {0xEE, 0x07}, {0xBB, 0x01, 0x0C}};
}

// ------------------------------------------------------------------------------------------------

struct Options {
  std::string kind{"all"};
  std::uint64_t count{1000};
  std::uint64_t seed{1};
  std::int64_t index{-1};
  bool show{false};
};

std::uint64_t inputSeed(const std::string& kind, std::uint64_t seed, std::uint64_t i) {
  std::uint64_t h = std::hash<std::string>{}(kind) ^ (seed * 0x9E3779B97F4A7C15ULL);
  h ^= i + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  return h;
}

int runKind(const std::string& kind, const Options& o, const Model& sv2) {
  std::array<std::uint64_t, kOutcomes> counts{};
  std::map<std::string, std::pair<std::uint64_t, std::string>> findings;  // first input per detail
  const bool binary = kind == "dxl" || kind == "bno055";
  const auto text_seeds = binary ? std::vector<std::string>{} : textSeeds(kind);
  const auto dxl_seeds = dynamixelSeeds();
  const auto bno_seeds = bno055Seeds();
  const std::uint64_t first = o.index >= 0 ? static_cast<std::uint64_t>(o.index) : 0;
  const std::uint64_t last = o.index >= 0 ? first + 1 : o.count;
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t i = first; i < last; ++i) {
    Mutator m(inputSeed(kind, o.seed, i));
    std::string text;
    std::vector<std::uint8_t> bytes;
    std::size_t requested = 8;
    if (kind == "dxl") {
      bytes = m.bytes(dxl_seeds[m.below(dxl_seeds.size())]);
    } else if (kind == "bno055") {
      bytes = m.bytes(bno_seeds[m.below(bno_seeds.size())]);
      requested = 1 + m.below(16);
    } else {
      text = m.text(text_seeds[m.below(text_seeds.size())], text_seeds);
    }
    if (o.show) {
      if (binary) {
        for (const auto b : bytes) std::printf("%02X ", b);
        std::printf("\n");
      } else {
        std::printf("%s\n---\n", text.c_str());
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    Verdict v;
    try {
      if (kind == "robot")
        v = checkRobot(text);
      else if (kind == "spec")
        v = checkSpec(text);
      else if (kind == "rig")
        v = checkRig(text, sv2);
      else if (kind == "log")
        v = checkLog(text);
      else if (kind == "gains")
        v = checkGains(text, sv2);
      else if (kind == "dxl")
        v = checkDynamixel(bytes);
      else
        v = checkBno055(bytes, requested);
    } catch (const std::exception& e) {
      v = {Outcome::kException, e.what()};
    } catch (...) {
      v = {Outcome::kException, "unknown exception"};
    }
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(2))
      v = {Outcome::kSlow, "over 2 s"};
    ++counts[static_cast<std::size_t>(v.outcome)];
    if (o.show)
      std::printf("%s %s\n", kOutcomeNames[static_cast<int>(v.outcome)], v.detail.c_str());
    if (v.outcome != Outcome::kAccepted && v.outcome != Outcome::kRefused) {
      const std::string key =
          std::string(kOutcomeNames[static_cast<int>(v.outcome)]) + ": " + v.detail.substr(0, 160);
      findings.try_emplace(key, i, key);
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%-7s %9llu inputs", kind.c_str(), static_cast<unsigned long long>(last - first));
  for (int k = 0; k < kOutcomes; ++k)
    std::printf("  %s %llu",
                kOutcomeNames[k],
                static_cast<unsigned long long>(counts[static_cast<std::size_t>(k)]));
  std::printf("  (%.1f s)\n", wall);
  std::size_t shown = 0;
  for (const auto& [key, first_input] : findings)
    if (++shown <= 12)
      std::printf("  input %llu (--kind %s --seed %llu --index %llu --show): %s\n",
                  static_cast<unsigned long long>(first_input.first),
                  kind.c_str(),
                  static_cast<unsigned long long>(o.seed),
                  static_cast<unsigned long long>(first_input.first),
                  key.c_str());
  if (findings.size() > 12)
    std::printf("  … and %zu more distinct findings\n", findings.size() - 12);
  return findings.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string_view arg = argv[a];
    const auto value = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "softshape_fuzz: %s needs a value\n", argv[a]);
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--kind")
      o.kind = value();
    else if (arg == "--count")
      o.count = std::stoull(value());
    else if (arg == "--seed")
      o.seed = std::stoull(value());
    else if (arg == "--index")
      o.index = std::stoll(value());
    else if (arg == "--show")
      o.show = true;
    else {
      std::fprintf(stderr,
                   "usage: softshape_fuzz [--kind robot|spec|rig|log|gains|dxl|bno055|all] "
                   "[--count N] [--seed S] [--index I] [--show]\n");
      return 2;
    }
  }
  const Model sv2 = buildModel(loadRobot("sv2").value()).value();
  const std::vector<std::string> kinds = {"robot", "spec", "rig", "log", "gains", "dxl", "bno055"};
  int status = 0;
  for (const auto& kind : kinds)
    if (o.kind == "all" || o.kind == kind) status |= runKind(kind, o, sv2);
  return status;
}
