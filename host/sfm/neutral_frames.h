// Neutral-frame selection (DESIGN §2.2): frames whose landmarks fit the neutral landmark model
// within a threshold are kept, the rest are "overreacted"; the best fit is the reference frame.
// Then the frames that go into the flow and factorization: as varied in head pose as possible.
#pragma once

#include <vector>

#include "host/sfm/landmark_model.h"

namespace facexfer::sfm {

struct NeutralSelection {
  std::vector<int> kept;        // indices into the fits, ascending
  std::vector<int> overreacted; // indices with residual > threshold, ascending
  int reference = -1;           // index of the lowest residual (first one on ties); -1 if no fits
};

// `fits`: one per frame that has landmarks. A frame is kept when residual <= threshold.
NeutralSelection select_neutral_frames(const std::vector<LandmarkFit>& fits, double threshold);

// Up to `count` of the `kept` indices, the reference first, then greedily the one whose head
// rotation is farthest from all already chosen (farthest-point sampling in rotation angle; ties go
// to the earlier frame), so that the factorization sees the widest spread of views. Returned in
// ascending order after the reference.
std::vector<int> select_pose_diverse_frames(const std::vector<LandmarkFit>& fits, const std::vector<int>& kept,
                                            int reference, int count);

}  // namespace facexfer::sfm
