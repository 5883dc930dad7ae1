#include "tests/mapping/mapping_fixture.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "host/io/landmarks_json.h"
#include "host/io/obj.h"
#include "tests/common/test_data.h"

namespace facexfer::testing {

namespace {
LandmarkedMesh load(const std::string& name, const std::string& mesh_rel, const std::filesystem::path& landmarks) {
  LandmarkedMesh m;
  m.name = name;
  auto mesh = io::read_obj(data_path(mesh_rel));
  EXPECT_TRUE(mesh.ok()) << mesh.status().message();
  if (!mesh.ok()) return m;
  m.mesh = std::move(mesh).value();
  auto lm = io::read_landmarks_json(landmarks, m.mesh);
  EXPECT_TRUE(lm.ok()) << lm.status().message();
  if (lm.ok()) m.landmarks = std::move(lm).value();
  return m;
}
}  // namespace

const LandmarkedMesh& ict_neutral() {
  static const LandmarkedMesh m = load("ict-facekit", "ict-facekit/generic_neutral_mesh.obj",
                                       data_path("ict-facekit/vertex_indices.json"));
  return m;
}

const std::vector<LandmarkedMesh>& landmarked_shared_meshes() {
  static const std::vector<LandmarkedMesh> all = [] {
    std::vector<LandmarkedMesh> v;
    for (const std::string& rel : shared_neutral_meshes()) {
      const std::string folder = std::filesystem::path(rel).parent_path().string();
      if (folder == "ict-facekit") {
        v.push_back(ict_neutral());
        continue;
      }
      const auto sidecar = source_dir() / "tests" / "data" / "landmarks" / (folder + ".landmarks.json");
      if (std::filesystem::exists(sidecar)) v.push_back(load(folder, rel, sidecar));
    }
    return v;
  }();
  return all;
}

const LandmarkedMesh* landmarked_shared_mesh(const std::string& name) {
  for (const LandmarkedMesh& m : landmarked_shared_meshes())
    if (m.name == name) return &m;
  return nullptr;
}

}  // namespace facexfer::testing
