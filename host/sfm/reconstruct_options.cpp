// The option check of the video stage, without OpenCV or dlib: compiled into the stage and into
// the facexfer binary (host/cli/CMakeLists.txt), so that `reconstruct` refuses a bad option
// before it loads the stage's module (0.2 s, and the module may be missing).
#include "host/sfm/reconstruct.h"

namespace facexfer::sfm {

Status validate_reconstruct_options(const ReconstructOptions& o) {
  struct Check {
    bool ok;
    const char* what;  // the CLI option (or field) and its range
  };
  const Check checks[] = {
      {o.stride >= 1, "--stride must be >= 1"},
      {o.start >= 0, "--start must be >= 0"},
      {o.max_frames >= 0, "--max-frames must be >= 0"},
      {o.max_side >= 0, "--max-side must be >= 0"},
      {o.detect_every >= 1, "--detect-every must be >= 1"},
      {o.flow_frames >= 3, "--flow-frames must be >= 3"},
      {o.grid_step >= 1.0, "--grid-step must be >= 1"},
      {o.neutral_threshold > 0, "--threshold must be > 0"},
      {o.min_frames >= 3, "--min-frames must be >= 3"},
      {o.forehead >= 0, "--forehead must be >= 0"},
      {o.fb_threshold > 0, "--fb-threshold must be > 0"},
      {o.min_track_fraction > 0 && o.min_track_fraction <= 1, "--track-fraction must be in (0, 1]"},
      {o.min_late_fraction > 0 && o.min_late_fraction <= 1, "--late-fraction must be in (0, 1]"},
      {o.late_depth_ratio >= 0 && o.late_depth_ratio < 1, "late_depth_ratio (no option) must be in [0, 1)"},
      {o.outlier_factor > 1, "outlier_factor (no option) must be > 1"},
      {o.flow_highpass >= 0 && o.flow_highpass < 1, "--flow-highpass must be in [0, 1)"},
  };
  for (const Check& c : checks)
    if (!c.ok) return error(c.what);  // NaN fails every check too
  return ok_status();
}

}  // namespace facexfer::sfm
