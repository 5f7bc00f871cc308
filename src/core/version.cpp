#include "softshape/core/version.hpp"

#ifndef SOFTSHAPE_PROJECT_VERSION
#error "SOFTSHAPE_PROJECT_VERSION is set by src/core/CMakeLists.txt"
#endif

namespace softshape {

std::string_view version() noexcept {
  return SOFTSHAPE_PROJECT_VERSION;
}

}  // namespace softshape
