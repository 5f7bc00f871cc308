option(SOFTSHAPE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SOFTSHAPE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SOFTSHAPE_BUILD_APPS "Build the softshape command-line tool" ON)
option(SOFTSHAPE_WARNINGS_AS_ERRORS "Treat warnings on softshape's own targets as errors" OFF)
option(SOFTSHAPE_CHECK_RUNTIME_MALLOC "Compile with EIGEN_RUNTIME_NO_MALLOC so hot paths can forbid Eigen allocation" OFF)
# The dynamics evaluate eight Gauss nodes per vector instruction where the CPU has 512-bit vectors
# (docs/performance.md: SV2 forward dynamics 2.7 µs with SSE2, 2.1 µs with AVX2, 1.6 µs with
# AVX-512). softshape is built from source on the machine that runs it (the lab PC, CI), so the
# dev and release presets build for the host CPU; the asan and release-portable presets do not.
# Binaries built with this ON may not start on an older CPU.
option(SOFTSHAPE_NATIVE "Build every target for the host CPU (-march=native)" OFF)
if(SOFTSHAPE_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native SOFTSHAPE_HAS_MARCH_NATIVE)
  if(NOT SOFTSHAPE_HAS_MARCH_NATIVE)
    message(FATAL_ERROR "SOFTSHAPE_NATIVE=ON but ${CMAKE_CXX_COMPILER} does not take -march=native; "
                        "configure with -DSOFTSHAPE_NATIVE=OFF (or the release-portable preset)")
  endif()
  # All targets, not only ours: inline functions (Eigen, the standard library) must be compiled
  # for one instruction set throughout, or the linker may keep a copy built for another.
  add_compile_options(-march=native)
endif()

# Portable builds dispatch the hot dynamics kernels on the CPU's instruction set at start-up
# (include/softshape/core/isa_dispatch.hpp: GCC function multi-versioning for x86-64-v4, -v3 and the
# baseline; docs/performance.md "Portable builds"). Native builds need none. Off under the
# sanitizers: with ASan at -O1 the flattened clones of the chain pass take over 20 minutes to
# compile.
set(softshape_dispatch_default OFF)
if(NOT SOFTSHAPE_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(softshape_dispatch_default ON)
endif()
option(SOFTSHAPE_RUNTIME_DISPATCH "Dispatch the dynamics kernels on the CPU's instruction set (portable x86-64 GCC builds)" ${softshape_dispatch_default})
if(SOFTSHAPE_RUNTIME_DISPATCH)
  if(SOFTSHAPE_NATIVE)
    message(FATAL_ERROR "SOFTSHAPE_RUNTIME_DISPATCH=ON needs SOFTSHAPE_NATIVE=OFF (a native build is already for its CPU)")
  endif()
  add_compile_definitions(SOFTSHAPE_RUNTIME_DISPATCH=1)
endif()
