#include "tests/common/test_data.h"

#include <cstdlib>
#include <unistd.h>

namespace facexfer::testing {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("FACEXFER_DATA"); env && *env) return env;
  return FACEXFER_TEST_DATA_DIR;
}

std::filesystem::path data_path(const std::string& relative) { return data_dir() / relative; }
std::filesystem::path binary_dir() { return FACEXFER_BINARY_DIR; }
std::filesystem::path source_dir() { return FACEXFER_SOURCE_DIR; }

std::filesystem::path temp_dir(const std::string& name) {
  auto base = std::filesystem::temp_directory_path() / ("facexfer-test-" + std::to_string(getpid()));
  auto dir = base / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  static struct Cleanup {
    std::filesystem::path p;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(p, ec);
    }
  } cleanup{base};
  return dir;
}

const std::vector<std::string>& shared_neutral_meshes() {
  static const std::vector<std::string> meshes = {
      "ict-facekit/generic_neutral_mesh.obj", "jeeliz-boy/base.obj", "jeeliz-fox/base.obj",
      "mediapipe/canonical_face_model.obj", "lee-perry-smith/LeePerrySmith.obj"};
  return meshes;
}

}  // namespace facexfer::testing
