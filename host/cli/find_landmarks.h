// For the commands that need a face's 68 landmarks (map, transfer) and are given a face without
// them: the points `facexfer landmarks` finds (render from the front, dlib, lift onto the skin).
#pragma once

#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::cli {

// What the `landmarks` command is given besides the file, so that it sees the mesh the caller
// read: its --device (empty: the default), --meshes (those chosen of a glTF; empty: all) and
// --texture (empty: the mesh's own colour map, if any).
struct FindLandmarksOptions {
  std::string device;
  std::vector<std::string> meshes;
  std::string texture;
};

// Runs the `landmarks` command itself on `path` (whose neutral is `mesh`) into a temporary file
// and reads it back; its messages go to stderr as they are. Error when it finds no face (an
// animal, a face turned away) or cannot render.
Result<Landmarks> find_landmarks(const std::string& path, const Mesh& mesh, const FindLandmarksOptions& options);

// The landmarks of the `what` face ("source" or "target") at `path`, given without any: found
// with find_landmarks after a line on stderr saying so (prefixed "[command]"), or, with
// `no_find` (--no-find-landmarks) or when none are found, an error "--WHAT PATH: no landmarks
// found (...)" naming the ways to give them.
Result<Landmarks> landmarks_of_face_without(const std::string& command, const std::string& what,
                                            const std::string& path, const Mesh& mesh, bool no_find,
                                            const FindLandmarksOptions& options);

}  // namespace facexfer::cli
