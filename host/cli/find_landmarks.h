// For the commands that need a face's 68 landmarks (map, transfer) and are given a face without
// them: the points `facexfer landmarks` finds (render from the front, dlib, lift onto the skin).
#pragma once

#include <string>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::cli {

// Runs the `landmarks` command itself on `path` (whose neutral is `mesh`) into a temporary file
// and reads it back; its messages go to stderr as they are. `device`: its --device (empty: the
// default). Error when it finds no face (an animal, a face turned away) or cannot render.
Result<Landmarks> find_landmarks(const std::string& path, const Mesh& mesh, const std::string& device);

// The message for a face without landmarks: "--WHAT PATH: no landmarks found (...)" with the
// ways to give them; `failure` (when finding them failed) is said in the middle.
std::string no_landmarks_message(const std::string& what, const std::string& path, const std::string& failure = "");

}  // namespace facexfer::cli
