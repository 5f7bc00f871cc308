#pragma once
// Error tier 1: broken invariants abort with file, line and condition (docs/conventions.md).

#include <stdexcept>

namespace softshape::detail {
[[noreturn]] void abortWithMessage(const char* condition, const char* file, int line) noexcept;
}  // namespace softshape::detail

/// Always-on check of a programming invariant; aborts on failure.
#define SOFTSHAPE_DEMAND(condition)                                          \
  do {                                                                       \
    if (!(condition)) {                                                      \
      ::softshape::detail::abortWithMessage(#condition, __FILE__, __LINE__); \
    }                                                                        \
  } while (false)

/// Debug-only check (compiled for syntax in every build).
#ifdef NDEBUG
#define SOFTSHAPE_ASSERT(condition) \
  do {                              \
    if (false && (condition)) {     \
    }                               \
  } while (false)
#else
#define SOFTSHAPE_ASSERT(condition) SOFTSHAPE_DEMAND(condition)
#endif
