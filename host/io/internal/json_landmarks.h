// Private to facexfer_io: landmarks <-> nlohmann::json, shared by the sidecar reader/writer and
// the glTF extras (mesh.extras.facexfer.landmarks), so that both speak exactly one format.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::io::internal {

// Accepts an array of 68 entries, each an integer vertex index, {"vertex": i} or
// {"triangle": t, "bary": [a, b, c]}. Checks shapes only; `name` prefixes messages.
Result<Landmarks> landmarks_from_json(const nlohmann::json& array, const std::string& name);
// Checks every landmark against `mesh` (indices in range, barycentrics valid); messages name
// `name` and the landmark.
Status check_landmarks(const Landmarks& landmarks, const Mesh& mesh, const std::string& name);
// The array written by the sidecar and the glTF extras.
nlohmann::json landmarks_to_json(const Landmarks& landmarks);

}  // namespace facexfer::io::internal
