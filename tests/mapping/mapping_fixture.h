// Shared meshes of the mapping tests, loaded once per process (geometry-central's asset fixture).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer::testing {

struct LandmarkedMesh {
  std::string name;  // "ict-facekit", "jeeliz-boy", ...
  Mesh mesh;
  Landmarks landmarks;
};

// ICT FaceKit's generic neutral with its 68 landmarks (vertex_indices.json).
const LandmarkedMesh& ict_neutral();
// Every shared neutral mesh (test_data.h shared_neutral_meshes) that has landmarks: ICT's own, or a
// sidecar tests/data/landmarks/<folder>.landmarks.json (made with automatic landmarks).
const std::vector<LandmarkedMesh>& landmarked_shared_meshes();
// The one of them named `name` ("jeeliz-boy"), or nullptr.
const LandmarkedMesh* landmarked_shared_mesh(const std::string& name);

}  // namespace facexfer::testing
