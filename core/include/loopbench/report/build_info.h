#pragma once

#include <string>

namespace loopbench {

// What this binary was built from and how (generated at build time by cmake/WriteBuildInfo.cmake into the
// library loopbench::report, so that a new commit relinks only the programs that link it).
struct BuildInfo {
  std::string version;
  std::string git_sha;  // "<sha>-dirty" when built from a tree with uncommitted changes
  std::string build_type;
  std::string compiler;
  std::string flags;
};

const BuildInfo& GetBuildInfo();

}  // namespace loopbench
