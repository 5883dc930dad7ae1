// The environment the benches give the programs they start (host/core/process_memory.h). The
// re-exec itself is tested on the built binary (cliStart.ReExecutesOnceForHugePagesUnlessTold).
#include "host/core/process_memory.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace facexfer {
namespace {

TEST(ProcessMemory, OtherProgramsGetTheTunablesTheUserStartedWith) {
  unsetenv("FACEXFER_GLIBC_TUNABLES_BEFORE");
  EXPECT_EQ(original_tunables_prefix(), "") << "nothing was added: nothing to undo";
  setenv("FACEXFER_GLIBC_TUNABLES_BEFORE", "", 1);
  EXPECT_EQ(original_tunables_prefix(), "env -u GLIBC_TUNABLES ");
  setenv("FACEXFER_GLIBC_TUNABLES_BEFORE", "glibc.malloc.check=3:a'b", 1);
  EXPECT_EQ(original_tunables_prefix(), "env GLIBC_TUNABLES='glibc.malloc.check=3:a'\\''b' ");
  unsetenv("FACEXFER_GLIBC_TUNABLES_BEFORE");
}

}  // namespace
}  // namespace facexfer
