#pragma once
// The built-in experiment specs (experiments/*.yaml), embedded at configure time into
// builtin_specs_generated.cpp by src/experiment/CMakeLists.txt.
#include <span>
#include <string_view>

namespace softshape::experiment {

struct BuiltinSpecFile {
  std::string_view name;  ///< file stem, e.g. "m1_si"
  std::string_view text;  ///< YAML text
};

std::span<const BuiltinSpecFile> builtinSpecFiles();

}  // namespace softshape::experiment
