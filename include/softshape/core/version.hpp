#pragma once
// The version written into logs, summaries and `softshape --version`.

#include <string_view>

namespace softshape {

/// The project version (CMake's PROJECT_VERSION), e.g. "0.1.0". In softshape::core.
[[nodiscard]] std::string_view version() noexcept;

/// The instruction set the dynamics kernels run with in this process: "native" (a -march=native
/// build), "x86-64-v4", "x86-64-v3" or "x86-64" (a portable build's runtime dispatch,
/// core/isa_dispatch.hpp, choosing by the CPU) or "baseline" (no dispatch). In softshape::core.
[[nodiscard]] std::string_view kernelInstructionSet() noexcept;

/// The commit the binary was built from (`git rev-parse --short=12 HEAD` at build time), or
/// "unknown" outside a git checkout. Defined in softshape::buildinfo (a generated source refreshed
/// on every build, so only the targets that link it relink after a commit).
[[nodiscard]] std::string_view gitHash() noexcept;

}  // namespace softshape
