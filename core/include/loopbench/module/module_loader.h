#pragma once

// Loading loopbench's own shared modules with dlopen() on first use, so that a program maps the heavy
// libraries behind them only when it needs them: core's libloopbench_ceres.so (Ceres and its SuiteSparse,
// LAPACK, glog tree), plots' libloopbench_osmesa.so (libOSMesa and LLVM) and libloopbench_text.so (FreeType).

#include <string>

namespace loopbench::internal {

// dlopen()s `file_name` from the path in $`env_var` when that is set, else next to the executable, else at
// `build_path` (where the build tree put it), and checks that its `abi_symbol`() returns `abi`. Returns the
// handle (never closed), or null with *error naming every path tried and why it failed.
void* LoadModule(const char* file_name, const char* env_var, const char* build_path, const char* abi_symbol,
                 int abi, std::string* error);

}  // namespace loopbench::internal
