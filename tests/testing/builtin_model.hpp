#pragma once
// A built-in robot (robots/<name>.yaml: sv1, sv2, sv1_rig) as a Model, for tests. A robot that does
// not load or build fails the test with the library's message and throws (bad_expected_access),
// so nothing runs on a half-made model.

#include <gtest/gtest.h>
#include <string>

#include "softshape/model/model.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::testing {

inline Model builtinModel(const std::string& name) {
  auto description = loadRobot(name);
  EXPECT_TRUE(description) << name << ": " << description.error().message;
  auto model = buildModel(description.value());
  EXPECT_TRUE(model) << name << ": " << model.error().message;
  return std::move(model).value();
}

}  // namespace softshape::testing
