#include "vsgrasp/clouds/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <system_error>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp {

fs::path executableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("/proc/self/exe: cannot locate the running executable: " + ec.message());
  return exe.parent_path();
}

const void* loadModule(const std::string& file_name, const char* entry) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::string>, const void*> loaded;  // (file, entry) -> table
  const std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_pair(file_name, std::string(entry));
  if (const auto it = loaded.find(key); it != loaded.end()) return it->second;

  // $VSGRASP_MODULE_DIR (programs outside an install prefix), next to the
  // executable (build/bin), then the install layout's lib/vsgrasp/
  // (VSGRASP_BIN_TO_MODULE_DIR, from GNUInstallDirs).
  const fs::path dir = executableDir();
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("VSGRASP_MODULE_DIR"); env && *env) candidates.push_back(fs::path(env) / file_name);
  candidates.push_back(dir / file_name);
  candidates.push_back((dir / VSGRASP_BIN_TO_MODULE_DIR / file_name).lexically_normal());
  std::error_code ec;
  const fs::path* found = nullptr;
  for (const fs::path& c : candidates)
    if (fs::is_regular_file(c, ec)) {
      found = &c;
      break;
    }
  if (!found) {
    std::string looked;
    for (const fs::path& c : candidates) looked += (looked.empty() ? "" : ", ") + c.string();
    throw Error(file_name + ": module not found (looked for " + looked + ")");
  }
  // Never unloaded: the function tables it hands out live as long as the process.
  void* handle = dlopen(found->c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw Error(found->string() + ": cannot load module: " + dlerror());
  dlerror();
  void* sym = dlsym(handle, entry);
  if (const char* err = dlerror(); err || !sym)
    throw Error(found->string() + ": module has no entry point " + entry + ": " + (err ? err : "null symbol"));
  const void* api = reinterpret_cast<const void* (*)()>(sym)();
  if (!api) throw Error(found->string() + ": module entry point " + entry + " returned nothing");
  loaded.emplace(key, api);
  return api;
}

}  // namespace vsgrasp
