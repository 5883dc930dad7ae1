// A rig's GLB (host/io/gltf.h) plus one glTF animation of its morph weights: the target's
// performance of a sequence transfer (issue 4 item 4).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

// Writes `rig` as write_gltf does (GLB for ".glb", embedded JSON for ".gltf") and adds animation
// `name`: one LINEAR sampler over `times` (seconds, strictly increasing, #frames) driving the
// "weights" of the rig's mesh node; `weights` is #frames x #shapes in rig.names order. Atomic:
// on failure nothing is left at `path`. Errors: sizes that disagree, times not increasing or
// not finite, non-finite weights, no frames.
Status write_gltf_animation(const Rig& rig, const std::vector<float>& times, const Eigen::MatrixXf& weights,
                            const std::filesystem::path& path, const std::string& name = "performance");

}  // namespace facexfer::transfer
