#include "softshape/core/version.hpp"

#include "softshape/core/isa_dispatch.hpp"

#ifndef SOFTSHAPE_PROJECT_VERSION
#error "SOFTSHAPE_PROJECT_VERSION is set by src/core/CMakeLists.txt"
#endif
#ifndef SOFTSHAPE_NATIVE_KERNELS
#error "SOFTSHAPE_NATIVE_KERNELS is set by src/core/CMakeLists.txt"
#endif

namespace softshape {

std::string_view version() noexcept {
  return SOFTSHAPE_PROJECT_VERSION;
}

std::string_view kernelInstructionSet() noexcept {
#if SOFTSHAPE_NATIVE_KERNELS
  return "native";  // SOFTSHAPE_NATIVE: every target built with -march=native
#elif SOFTSHAPE_ISA_DISPATCH_ACTIVE
  // The resolvers GCC generates for target_clones test the same ISA levels, best first.
  __builtin_cpu_init();
  if (__builtin_cpu_supports("x86-64-v4")) return "x86-64-v4";
  if (__builtin_cpu_supports("x86-64-v3")) return "x86-64-v3";
  return "x86-64";
#else
  return "baseline";
#endif
}

}  // namespace softshape
