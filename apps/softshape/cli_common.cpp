#include "cli_common.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "softshape/model/robot_file.hpp"

namespace softshape::cli {

Expected<VectorX> parseVector(const std::string& flag,
                              const std::string& text,
                              Index expected_size) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || errno != 0 || !std::isfinite(x)) {
      return Error{"option " + flag + ": item '" + item + "' of '" + text +
                   "' is not a finite number"};
    }
    values.push_back(x);
  }
  if (static_cast<Index>(values.size()) != expected_size) {
    return Error{
        "option " + flag + ": got " + std::to_string(values.size()) + " values in '" + text +
        "', expected " + std::to_string(expected_size) +
        " (one per coordinate: Δx [rad], Δy [rad], δL [m] per segment, frozen ones left out)"};
  }
  VectorX v(expected_size);
  for (Index i = 0; i < expected_size; ++i) v[i] = values[static_cast<std::size_t>(i)];
  return v;
}

Expected<Model> loadModel(const std::string& name_or_path) {
  auto description = loadRobot(name_or_path);
  if (!description) return description.error();
  return buildModel(*description);
}

}  // namespace softshape::cli
