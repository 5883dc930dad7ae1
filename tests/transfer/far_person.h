// The ground truth's far person (`facexfer evaluate`'s default identity weights), remeshed: a
// realistic target of another topology, with its true correspondence, for the transfer tests.
#pragma once

#include "host/eval/protocols.h"
#include "host/mapping/remesh.h"
#include "tests/common/test_data.h"

namespace facexfer::testing {

// eval::remeshed_person of that person at about `vertices` vertices (uniform: scalp and neck
// too, else the face only). Tests using it link facexfer_eval.
inline Result<eval::EvalTarget> far_person(int vertices, bool uniform) {
  FX_ASSIGN_OR_RETURN(const Rig person,
                      mapping::make_ict_person(data_path("ict-facekit"), eval::EvalOptions{}.person_weights));
  return eval::remeshed_person(person, vertices, uniform);
}

}  // namespace facexfer::testing
