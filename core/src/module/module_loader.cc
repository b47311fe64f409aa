#include "loopbench/module/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace loopbench::internal {

void* LoadModule(const char* file_name, const char* env_var, const char* build_path, const char* abi_symbol,
                 int abi, std::string* error) {
  std::vector<std::string> paths;
  if (const char* env = std::getenv(env_var); env != nullptr && *env != '\0') {
    paths.push_back(env);
  } else {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) paths.push_back((exe.parent_path() / file_name).string());
    paths.push_back(build_path);
  }
  *error = std::string("cannot load ") + file_name;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      *error += "; " + path + ": no such file";
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      *error += "; " + std::string(why ? why : path);
      continue;
    }
    using AbiFn = int (*)();
    auto version = reinterpret_cast<AbiFn>(dlsym(handle, abi_symbol));
    if (version != nullptr && version() == abi) return handle;
    *error += "; " + path + ": not a module of this loopbench version";
  }
  return nullptr;
}

}  // namespace loopbench::internal
