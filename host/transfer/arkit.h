// ARKit's blendshape names (ARFaceAnchor.BlendShapeLocation), the names most face-capture tools
// and engines drive morph targets by: iPhone captures and Epic's Live Link Face, Unity and Unreal
// face rigs, three.js's face-capture examples. Read with --frames (sequence.h matches them to a
// rig's shapes); written with `transfer --arkit-names` / `convert --arkit-names`.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::transfer {

// The 52 names, in the order Live Link Face writes them.
extern const std::vector<std::string> kArkitShapeNames;

// How a rig's shapes get ARKit's names (pure name logic; arkit_names does not look at geometry).
struct ArkitNames {
  // One per input shape: the ARKit name it matches by shape_key (sequence.h: eyeBlink_L is
  // eyeBlinkLeft), else its own name. A second shape matching a name already taken keeps its own.
  std::vector<std::string> names;
  size_t renamed = 0;
  // ARKit shapes the rig has only as a left and a right half (ICT FaceKit's browInnerUp_L/_R,
  // cheekPuff_L/_R): added as the halves' sum, the halves kept. Indices into the input shapes.
  std::vector<std::pair<std::string, std::array<size_t, 2>>> sums;
  std::vector<std::string> missing;    // ARKit shapes neither matched nor formed (tongueOut on ICT FaceKit)
  std::vector<std::string> unmatched;  // input shapes with no ARKit name, kept as they are
};
ArkitNames arkit_names(const std::vector<std::string>& shape_names);

// The rig with the names of `plan` (made from rig.names) and its sums appended after its own
// shapes. Precondition: plan = arkit_names(rig.names).
void apply_arkit_names(const ArkitNames& plan, Rig& rig);

// One line for the user: how many shapes took ARKit's names, the sums, what is missing or kept.
std::string describe(const ArkitNames& plan);

}  // namespace facexfer::transfer
