// The target's own blendshapes beside the transferred ones (`facexfer transfer`, unless
// --drop-target-morphs). A character often comes with morph targets of its own (visemes,
// correctives, an artist's blink); a transfer that added ARKit's shapes and lost those would
// cost the user work they cannot get back.
#pragma once

#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

// What with_target_shapes made of the two sets, for messages and for animations.
struct TargetShapes {
  size_t kept = 0;                    // the target's own shapes in the result (replaced ones included)
  // The target's own shapes the transfer also made, in its order: "jawOpen", or with another
  // spelling "eyeBlinkLeft (by eyeBlink_L)".
  std::vector<std::string> replaced;
  // Per shape of the result: the index of the transferred shape it is, or -1 for one of the
  // target's own (a performance's weight column goes to its shape: 0 for the target's own).
  std::vector<int> from_transfer;
};

// The result rig of a transfer onto a target with blendshapes of its own: the target's shapes
// first, in the target's order and with their names (a glTF's morph target indices and names
// stay, so that its animations and an engine's bindings of them still mean the same), each one
// that a transferred shape stands for taking that shape's displacements, then the other
// transferred shapes in their order. A transferred shape stands for an own shape of its name,
// else for the one own shape of its spelling as --frames matches names (shape_key, sequence.h:
// a character's ARKit eyeBlinkLeft takes ICT FaceKit's eyeBlink_L), each at most once. Neutral and landmarks are the
// transferred rig's. `own_names` and `own_deltas` have one entry per shape, each delta #V x 3 with
// #V the transferred rig's vertex count. Errors: sizes that disagree (naming the shape).
Result<Rig> with_target_shapes(const Rig& transferred, const std::vector<std::string>& own_names,
                               const std::vector<MatrixX3f>& own_deltas, TargetShapes* info = nullptr);

}  // namespace facexfer::transfer
