#pragma once
// The one reader of whole input files: regular files only, of bounded size.

#include <cstdint>
#include <string>

#include "softshape/core/expected.hpp"

namespace softshape {

/// Largest YAML file (robot, experiment spec, rig file) the project reads: 16 MiB.
inline constexpr std::uint64_t kMaxYamlFileBytes = std::uint64_t{1} << 24;

/// Reads the whole file at `path`. Refused before anything is read: a path that is not a regular
/// file (a device such as /dev/zero, a pipe, a folder; links are followed) and a file larger than
/// `max_bytes`. Errors "<path>: cannot read the <what>: <reason>" and "<path>: <n> bytes exceed the
/// limit of <max_bytes> bytes for a <what>".
[[nodiscard]] Expected<std::string> readFileBounded(const std::string& path,
                                                    std::uint64_t max_bytes,
                                                    const std::string& what = "file");

}  // namespace softshape
