#include <dlfcn.h>

#include <stdexcept>
#include <string>

#include "ceres/ceres_module.h"
#include "loopbench/module/module_loader.h"

namespace loopbench::internal {

const CeresModule& LoadCeresModule() {
  struct Loaded {
    CeresModule module;
    std::string error;  // why it could not be loaded (then module.solve is null)
  };
  static const Loaded loaded = [] {
    Loaded l;
    void* handle = LoadModule("libloopbench_ceres.so", "LOOPBENCH_CERES_MODULE", LOOPBENCH_CERES_MODULE_PATH,
                              LOOPBENCH_CERES_ABI_SYMBOL, kCeresModuleAbi, &l.error);
    if (handle == nullptr) return l;
    l.module.solve = reinterpret_cast<CeresSolveFn>(dlsym(handle, LOOPBENCH_CERES_SOLVE_SYMBOL));
    l.module.solve_leaves =
        reinterpret_cast<CeresSolveLeavesFn>(dlsym(handle, LOOPBENCH_CERES_SOLVE_LEAVES_SYMBOL));
    if (l.module.solve == nullptr || l.module.solve_leaves == nullptr) {
      l.module = {};
      l.error = "Ceres module: entry points missing";
    }
    return l;
  }();
  if (loaded.module.solve == nullptr) throw std::runtime_error(loaded.error);
  return loaded.module;
}

}  // namespace loopbench::internal
