// A rig's GLB (host/io/gltf.h) plus one glTF animation of its morph weights: the target's
// performance of a sequence transfer (issue 4 item 4), and the same read as a source's.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"
#include "host/transfer/sequence.h"

namespace facexfer::transfer {

// Writes `rig` as write_gltf does (GLB for ".glb", embedded JSON for ".gltf") and adds animation
// `name`: one LINEAR sampler over `times` (seconds, strictly increasing, #frames) driving the
// "weights" of the rig's mesh node; `weights` is #frames x #shapes in rig.names order. Atomic:
// on failure nothing is left at `path`. Errors: sizes that disagree, times not increasing or
// not finite, non-finite weights, no frames.
Status write_gltf_animation(const Rig& rig, const std::vector<float>& times, const Eigen::MatrixXf& weights,
                            const std::filesystem::path& path, const std::string& name = "performance");

// A source performance given as a glTF animation of morph weights (`transfer --frames
// FILE.glb`): the first animation with a "weights" channel, that channel's mesh, whose target
// names come from its extras.targetNames (or its first primitive's: the convention Blender,
// three.js and write_gltf_animation follow). One frame per key: LINEAR and STEP keys as they are,
// CUBICSPLINE keys' values (their tangents dropped). Accessors as read_gltf reads them
// (io::read_gltf_accessor: floats or normalised integers, sparse included). Errors name the
// file: not glTF, no such animation, no target names, a count that does not fit the mesh's
// targets, times not increasing.
Result<WeightFrames> read_gltf_weights(const std::filesystem::path& path);

}  // namespace facexfer::transfer
