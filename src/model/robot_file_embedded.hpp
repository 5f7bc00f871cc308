#pragma once
// The robots/*.yaml texts embedded at build time (generated embedded_robots.cpp, see
// CMakeLists.txt).

#include <span>

namespace softshape::detail {

struct EmbeddedRobot {
  const char* name;    ///< built-in name, e.g. "sv1"
  const char* source;  ///< "robots/sv1.yaml", used in messages
  const char* text;    ///< the YAML text
};

/// All embedded robots, sorted by name.
std::span<const EmbeddedRobot> embeddedRobots();

}  // namespace softshape::detail
