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
