// Rigid parts: a separate part of the target (teeth, an eyeball: a connected component that holds
// no landmark) that maps onto source parts moving as one rigid body in every shape of the rig
// moves as one rigid body too.
//
// Why: the mapping places each target vertex on its own, and inside the mouth the nearest source
// part need not be the one that corresponds. The Jeeliz boy's upper teeth row (1,713 vertices)
// lands partly on ICT FaceKit's upper teeth, which never move, partly on its lower teeth, which
// jawOpen turns with the jaw, and partly on its gums; jawOpen then tore the row apart: 310 of the
// boy's 331 flipped triangles in that shape were in its teeth and gums rows. A tooth does not
// bend, so the row takes the rigid motion of the vertices that landed on the part it lands on most.
// With rigid parts the boy's jawOpen flips 71 triangles (source: 54), jawLeft 21 (source: 39);
// the Jeeliz fox's jawOpen 7, where it flipped 408.
#pragma once

#include <cstdint>
#include <vector>

#include "host/core/status.h"
#include "host/mapping/mapping.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

struct RigidPartsOptions {
  // A source part is rigid when, in every shape, the best rigid motion of its neutral onto the
  // shape leaves no vertex farther than this x that shape's largest displacement (over the whole
  // source) from where the shape puts it. ICT FaceKit's lower teeth: at most 0.3 % in jawOpen;
  // its gums and mouth bag, which stretch as the jaw opens: 59 %.
  double tolerance = 0.02;
  // A target part moves rigidly when at least this share of its vertices lands on one group of
  // source parts that move together (the others may land on soft parts or on another group);
  // counted first on the rigid source parts only (then see soft_majority).
  double majority = 0.5;
  // ... and at least this many times as many as on any other group. A near tie is no verdict
  // from the votes: where the two groups hold nearly all of the part (soft_majority), the face
  // beside the part decides (rigid_parts.cpp); elsewhere the part keeps its motion vertex by
  // vertex. The Jeeliz fox's lower teeth land 190 to 176 on ICT FaceKit's upper and lower teeth
  // (a tie: the face turns them with the jaw), the Jeeliz boy's upper teeth 861 to 688 (a
  // verdict: they stay still in jawOpen, where they tore; its lower teeth land 1,117 to 135 on
  // the lower teeth). Chosen between those two: 1.08 and 1.25.
  double margin = 1.2;
  // The second count, with the vertices of soft source parts that move as a group does in every
  // shape (ICT FaceKit's upper gums stand still with its upper teeth, its lower gums turn with
  // the jaw), needs this share of the part's vertices on one group: a part landing on a soft
  // part whose pieces move in different ways is soft too. ICT FaceKit onto itself: its mouth bag
  // lands 1,285 / 1,690 on still and turning pieces, its corneas (which PupilDilate stretches)
  // 540 of 800 on still ones: both stay soft. The Jeeliz boy's tongue and mouth floor land
  // 1,779 of 1,779 and 511 of 513 on the jaw's: rigid (its artist's mouthOpen moves them as one
  // with the lower teeth); its upper gums, 712 of 1,021 on the still ones: soft.
  double soft_majority = 0.9;
};

struct RigidParts {
  struct Part {
    std::vector<int32_t> vertices;  // the target part's vertices, ascending
    std::vector<int32_t> anchors;   // those that landed on its group (the rigid fit's), ascending
  };
  std::vector<Part> parts;
  bool empty() const { return parts.empty(); }
};

// The target parts that move rigidly (see above): each part that lands with at least
// `majority` of its vertices on one group of source parts moving as one, and not wholly (a part
// wholly on one group moves with it already). `source_deltas`: every shape of the source rig
// (#Vs x 3 each), so that the groups do not depend on which shapes are transferred. Parts are
// counted with UV seams welded (mesh.h welded_components); a part with a landmark (the face) never
// moves rigidly. Preconditions: `mapping` was built for `source` and `target`; the landmarks are
// valid for their meshes (empty: every part is landmark-free). Errors: fields of the wrong size.
Result<RigidParts> find_rigid_parts(const Mesh& source, const Landmarks& source_landmarks,
                                    const std::vector<MatrixX3f>& source_deltas, const Mesh& target,
                                    const Landmarks& target_landmarks, const Mapping& mapping,
                                    const RigidPartsOptions& options = {});

// Replaces each rigid part's displacement in every field (#Vt x 3) by the rigid motion that best
// carries its anchors' neutral positions onto their displaced ones (least squares, no scaling).
// A part whose anchors span no plane (fewer than 3, or on one line) keeps its field.
void apply_rigid_parts(const RigidParts& parts, const MatrixX3f& target_neutral, std::vector<MatrixX3f>& fields);

}  // namespace facexfer::transfer
