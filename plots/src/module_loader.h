#pragma once

// Loading plots' own shared modules (libloopbench_osmesa.so, libloopbench_text.so) with dlopen(), so that
// their libraries (libOSMesa and LLVM, FreeType) are mapped only by programs that draw.

#include <string>

namespace loopbench::internal {

// dlopen()s `file_name` from the path in $`env_var` when that is set, else next to the executable, else at
// `build_path` (where the build tree put it), and checks that its `abi_symbol`() returns `abi`. Returns the
// handle (never closed), or null with *error naming every path tried and why it failed.
void* LoadModule(const char* file_name, const char* env_var, const char* build_path, const char* abi_symbol,
                 int abi, std::string* error);

}  // namespace loopbench::internal
