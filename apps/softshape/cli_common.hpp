#pragma once
// Shared helpers of the softshape command-line tool (thin: parsing and printing only).

#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape::cli {

/// Parses "a,b,c" into numbers; the error names the flag, the item and the expected count.
Expected<VectorX> parseVector(const std::string& flag,
                              const std::string& text,
                              Index expected_size);

/// Loads a built-in robot by name or a robot file by path and builds its Model.
Expected<Model> loadModel(const std::string& name_or_path);

}  // namespace softshape::cli
