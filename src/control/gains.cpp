// Gain strings "kp=1.5,kd=0.6,ki=0.2,p=2" and the controller factory by name.
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "softshape/control/controller.hpp"

namespace softshape::control {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = s.find(sep, start);
    out.push_back(trim(s.substr(start, pos == std::string_view::npos ? pos : pos - start)));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

bool parseNumber(std::string_view s, double& value) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const auto result = std::from_chars(s.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

struct ParsedKeys {
  bool kp{false}, kd{false}, ki{false}, p{false};
};

Status parseInto(std::string_view text, ControllerConfig& config, ParsedKeys& seen) {
  text = trim(text);
  if (text.empty()) return Status::ok();
  for (const std::string_view token : split(text, ',')) {
    const std::size_t eq = token.find('=');
    if (token.empty() || eq == std::string_view::npos) {
      return Error{"gains '" + std::string(text) + "': token '" + std::string(token) +
                   "' is not of the form key=value"};
    }
    const std::string key(trim(token.substr(0, eq)));
    const std::string_view value = trim(token.substr(eq + 1));
    bool* flag = nullptr;
    VectorX* target = nullptr;
    if (key == "kp") {
      flag = &seen.kp;
      target = &config.kp;
    } else if (key == "kd") {
      flag = &seen.kd;
      target = &config.kd;
    } else if (key == "ki") {
      flag = &seen.ki;
      target = &config.ki;
    } else if (key == "p") {
      flag = &seen.p;
    } else {
      return Error{"gains: unknown key '" + key + "': expected kp, kd, ki or p"};
    }
    if (*flag) return Error{"gains: key '" + key + "' given twice"};
    *flag = true;
    if (target == nullptr) {  // p: one integer >= 1
      double v = 0.0;
      if (!parseNumber(value, v) || v != std::floor(v) || v < 1.0 || v > 1000.0) {
        return Error{"gains: p = '" + std::string(value) + "': expected an integer in [1, 1000]"};
      }
      config.p = static_cast<int>(v);
      continue;
    }
    const auto parts = split(value, ':');
    VectorX values(static_cast<Index>(parts.size()));
    for (std::size_t i = 0; i < parts.size(); ++i) {
      double v = 0.0;
      if (!parseNumber(parts[i], v) || !std::isfinite(v)) {
        return Error{"gains: " + key + " = '" + std::string(value) + "': '" +
                     std::string(parts[i]) + "' is not a finite number"};
      }
      values[static_cast<Index>(i)] = v;
    }
    *target = values;
  }
  return Status::ok();
}

}  // namespace

Status parseGains(std::string_view text, ControllerConfig& config) {
  ParsedKeys seen;
  return parseInto(text, config, seen);
}

Expected<ControllerParams> makeController(const Model& model,
                                          std::string_view name,
                                          std::string_view gains,
                                          const ControllerConfig& base) {
  auto law = parseControlLaw(name);
  if (!law) return law.error();
  ControllerConfig config = base;
  config.law = *law;
  config.kp.resize(0);
  config.kd.resize(0);
  config.ki.resize(0);
  config.p = 2;
  ParsedKeys seen;
  if (auto s = parseInto(gains, config, seen); !s) return Error{s.message()};
  const std::string prefix = std::string(name) + ": ";
  if (!seen.kp) return Error{prefix + "missing gain kp"};
  if (!seen.kd) return Error{prefix + "missing gain kd"};
  if (hasIntegral(*law) && !seen.ki) return Error{prefix + "missing gain ki"};
  if (!hasIntegral(*law) && seen.ki) {
    return Error{prefix + "gain ki is not used by this controller (no integral action)"};
  }
  if (*law != ControlLaw::kPSatIDPoly && seen.p) {
    return Error{prefix + "p is only used by psatid-poly"};
  }
  return makeControllerParams(model, config);
}

}  // namespace softshape::control
