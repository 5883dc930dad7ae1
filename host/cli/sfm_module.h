// Loads the video stage's module (host/sfm/module.h) on first use.
#pragma once

#include "host/core/status.h"
#include "host/sfm/module.h"

namespace facexfer::cli {

// The module beside the running binary (or at $FACEXFER_SFM_MODULE), loaded once. Errors name
// the file and what went wrong (missing, not loadable, another version of facexfer).
Result<const sfm::Module*> sfm_module();

}  // namespace facexfer::cli
