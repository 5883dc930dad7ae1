#include "host/cli/sfm_module.h"

#include <dlfcn.h>

#include <cstdlib>
#include <system_error>

namespace facexfer::cli {

namespace {

std::filesystem::path module_path() {
  if (const char* env = std::getenv("FACEXFER_SFM_MODULE"); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(".") : exe.parent_path()) / sfm::kModuleFile;
}

Result<const sfm::Module*> load() {
  const std::filesystem::path path = module_path();
  const std::string where = "the video stage module " + path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return error(where + " is missing (it is built beside the facexfer binary; rebuild, or point "
                         "FACEXFER_SFM_MODULE at it)");
  // RTLD_LOCAL: OpenCV's and dlib's symbols stay the module's. Never closed: the process ends first.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) return error(where + " cannot be loaded: " + dlerror());
  using Entry = const sfm::Module* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, sfm::kModuleEntry));
  if (!entry) return error(where + " has no entry " + sfm::kModuleEntry + ": not a facexfer video stage module");
  const sfm::Module* m = entry();
  if (!m || m->version != sfm::kModuleVersion || m->size != sizeof(sfm::Module))
    return error(where + " is from another version of facexfer (module version " +
                 std::to_string(m ? m->version : -1) + ", this binary needs " + std::to_string(sfm::kModuleVersion) +
                 "): rebuild both");
  return m;
}

}  // namespace

Result<const sfm::Module*> sfm_module() {
  static const Result<const sfm::Module*> loaded = load();
  return loaded;
}

}  // namespace facexfer::cli
