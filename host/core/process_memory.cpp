#include "host/core/process_memory.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace facexfer {

namespace {

// Set across the re-exec: the GLIBC_TUNABLES the user started with (empty: none).
constexpr const char* kBefore = "FACEXFER_GLIBC_TUNABLES_BEFORE";

bool huge_pages_on_request() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  // "always [madvise] never": with [always] every process has them already, with [never] none.
  return std::getline(f, line) && line.find("[madvise]") != std::string::npos;
}

}  // namespace

void tune_process_memory(char** argv) {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#if defined(__linux__) && defined(__GLIBC__)
  const char* off = std::getenv("FACEXFER_NO_HUGE_PAGES");
  if (off && *off && std::strcmp(off, "0") != 0) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;  // set: by us, or by the user
  // Under valgrind the new image would run outside it (it follows no exec by default).
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload && std::strstr(preload, "vgpreload")) return;
  if (!argv || !argv[0] || !huge_pages_on_request()) return;
  std::string value = "glibc.malloc.hugetlb=1";
  if (tunables && *tunables) value = std::string(tunables) + ":" + value;
  // What the user had, for programs this one starts (original_tunables_prefix).
  if (setenv(kBefore, tunables ? tunables : "", 1) != 0) return;
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // The exec failed (no /proc, say): run without, and leave the environment as it was.
  if (tunables)
    setenv("GLIBC_TUNABLES", tunables, 1);
  else
    unsetenv("GLIBC_TUNABLES");
  unsetenv(kBefore);
#endif
}

std::string original_tunables_prefix() {
  const char* before = std::getenv(kBefore);
  if (!before) return "";
  if (!*before) return "env -u GLIBC_TUNABLES ";
  std::string quoted = "'";
  for (const char* c = before; *c; ++c) quoted += *c == '\'' ? std::string("'\\''") : std::string(1, *c);
  return "env GLIBC_TUNABLES=" + quoted + "' ";
}

}  // namespace facexfer
