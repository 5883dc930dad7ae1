// The landmark sidecar: the 68 iBUG / Multi-PIE landmarks of one mesh as JSON.
//
// Format written (and read):
//   {
//     "format": "facexfer-landmarks",      optional, informative
//     "convention": "ibug68",              optional, informative
//     "landmarks": [                       exactly 68 entries, in the iBUG order (jaw 0-16,
//       {"vertex": 1225},                  brows 17-26, nose 27-35, eyes 36-47, lips 48-67);
//       {"triangle": 311, "bary": [0.2, 0.3, 0.5]},   each a vertex index (0-based) or a point
//       ...                                on a triangle of the mesh's triangle list (Mesh::F,
//     ]                                    0-based) with barycentrics summing to 1
//   }
// Also read: a plain array of 68 vertex indices `[1225, 1888, ...]`, the same array under
// "landmarks", entries that are bare integers, and ICT FaceKit's vertex_indices.json (key
// "idx_to_landmark_verts").
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::io {

// Reads the landmarks of `mesh` from `path`. Errors name the file and, for a bad entry, the
// landmark (index and face region): not 68 entries, an entry of the wrong shape, a vertex or
// triangle index out of range for `mesh`, barycentrics that are not finite or do not sum to 1.
Result<Landmarks> read_landmarks_json(const std::filesystem::path& path, const Mesh& mesh);
// The same from text; `name` stands for the file in messages.
Result<Landmarks> parse_landmarks_json(std::string_view text, const std::string& name, const Mesh& mesh);

// Writes the format above (atomically). Precondition: 68 landmarks (an empty set is an error:
// there is nothing to write).
Status write_landmarks_json(const Landmarks& landmarks, const std::filesystem::path& path);
std::string format_landmarks_json(const Landmarks& landmarks);

// "jaw", "right brow", ... : the face region of iBUG landmark `i` (0..67), for messages.
const char* landmark_region(int i);

}  // namespace facexfer::io
