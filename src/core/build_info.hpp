#pragma once
// What this executable was built from: the release (CMake's project version), the git commit
// of the checkout at configure time ("unknown" outside a git checkout), the build type and the
// compiler flags. Filled in by CMake (src/core/build_info.cpp.in); `weft --version` prints it and
// every summary.json carries it (docs/outputs.md).
#include <string>

#include <nlohmann/json.hpp>

namespace weft {

struct BuildInfo {
  const char* version;     // e.g. "0.1.0"
  const char* commit;      // abbreviated commit hash, or "unknown"
  const char* build_type;  // CMAKE_BUILD_TYPE, e.g. "Release"
  const char* flags;       // the C++ compiler flags of the build type and the compile options
  const char* compiler;    // compiler id and version, e.g. "GNU 12.2.0"
};

const BuildInfo& build_info();

// "weft 0.1.0 (commit 1a801d9c2b3f, Release build, GNU 12.2.0, flags: -O3 -DNDEBUG ...)".
std::string version_line();

// Adds weft_version, weft_commit, build_type, build_flags and compiler to `out`.
void add_build_info(nlohmann::json& out);

}  // namespace weft
