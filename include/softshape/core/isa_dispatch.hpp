#pragma once
// Runtime dispatch on the instruction set for the hot numerical kernels of portable builds
// (docs/performance.md "Portable builds"). A function marked SOFTSHAPE_ISA_CLONES is compiled three
// times — for x86-64-v4 (AVX-512), x86-64-v3 (AVX2 + FMA) and the build's baseline — and the
// dynamic loader picks the best one for the CPU once, at start-up (GCC function multi-versioning
// through an ifunc resolver). `flatten` inlines everything the function calls into each clone, so
// the clone's loops are vectorised for its instruction set; nothing outside the clones is built
// for more than the baseline, so a binary still starts on any x86-64 CPU.
//
// On only where it helps and is safe: portable (not -march=native) GCC builds for x86-64 without
// sanitizers (SOFTSHAPE_RUNTIME_DISPATCH, set by cmake/SoftshapeOptions.cmake).

#if defined(SOFTSHAPE_RUNTIME_DISPATCH) && SOFTSHAPE_RUNTIME_DISPATCH && defined(__x86_64__) && \
    defined(__GNUC__) && !defined(__clang__)
#define SOFTSHAPE_ISA_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), flatten))
#define SOFTSHAPE_ISA_DISPATCH_ACTIVE 1
#else
#define SOFTSHAPE_ISA_CLONES
#define SOFTSHAPE_ISA_DISPATCH_ACTIVE 0
#endif
