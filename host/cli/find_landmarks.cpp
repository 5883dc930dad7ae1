#include "host/cli/find_landmarks.h"

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <vector>

#include "host/cli/cli.h"
#include "host/io/landmarks_json.h"

namespace facexfer::cli {

Result<Landmarks> find_landmarks(const std::string& path, const Mesh& mesh, const FindLandmarksOptions& options) {
  const Command& cmd = commands().at("landmarks");
  std::error_code ec;
  static int counter = 0;
  const std::filesystem::path dir = std::filesystem::temp_directory_path(ec) /
                                    ("facexfer-landmarks-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::create_directories(dir, ec);
  if (ec) return error("cannot make a temporary folder " + dir.string() + ": " + ec.message());
  const std::filesystem::path json = dir / "found.landmarks.json";
  std::vector<std::string> argv = {path, "-o", json.string()};
  if (!options.device.empty()) argv.insert(argv.end(), {"--device", options.device});
  if (!options.texture.empty()) argv.insert(argv.end(), {"--texture", options.texture});
  if (!options.meshes.empty()) {
    std::string names;
    for (const std::string& m : options.meshes) names += (names.empty() ? "" : ",") + m;
    argv.insert(argv.end(), {"--meshes", names});
  }
  Result<Landmarks> found = error("`facexfer landmarks` found none (its message is above)");
  if (auto a = Args::parse(argv, cmd.flags, cmd.options); !a.ok()) {
    found = a.status();
  } else if (cmd.run(*a) == kExitOk) {
    found = io::read_landmarks_json(json, mesh);
  }
  std::filesystem::remove_all(dir, ec);
  return found;
}

Result<Landmarks> landmarks_of_face_without(const std::string& command, const std::string& what,
                                            const std::string& path, const Mesh& mesh, bool no_find,
                                            const FindLandmarksOptions& options) {
  auto none = [&](const std::string& failure) {
    return error("--" + what + " " + path + ": no landmarks found (no <stem>.landmarks.json beside it, none in the file" +
                 (failure.empty() ? std::string() : ", and finding them failed: " + failure) + "; give --" + what +
                 "-landmarks FILE, or place them with `facexfer landmarks`)");
  };
  if (no_find) return none("");
  std::cerr << "[" << command << "] " << path << " has no landmarks: finding them (render + dlib, as `facexfer "
            << "landmarks`; to keep or correct them: facexfer landmarks " << path << " -o FILE, then --" << what
            << "-landmarks FILE)\n";
  auto found = find_landmarks(path, mesh, options);
  if (!found.ok()) return none(found.status().message());
  return found;
}

}  // namespace facexfer::cli
