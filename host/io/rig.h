// Loading and saving rigs (DESIGN §1): a neutral mesh, named blendshapes and the 68 landmarks,
// from whatever the user has: one glTF/GLB, one OBJ, or a folder of OBJs of one topology.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/io/landmarks_json.h"
#include "host/io/gltf.h"
#include "host/mesh/mesh.h"

namespace facexfer::io {

// What load_rig found at a path.
enum class RigSource {
  kGltf,          // .glb / .gltf: every mesh of its scene (io/gltf.h), its morph targets
  kObj,           // one .obj: a rig without blendshapes
  kIctFolder,     // ICT FaceKit: generic_neutral_mesh.obj + expression OBJs (+ identityNNN.obj)
  kJeelizFolder,  // Jeeliz: base.obj + morph_N.obj or morphN.obj, N = 0..10
  kObjFolder,     // any folder: neutral.obj / base.obj / one *neutral*.obj + expression OBJs
};
const char* rig_source_name(RigSource source);  // "glTF", "OBJ", "ICT FaceKit folder", ...

// The Jeeliz morph order, the same in every Jeeliz rig (data/README): morph N is kJeelizMorphNames[N].
inline constexpr const char* kJeelizMorphNames[11] = {
    "smileRight",    "smileLeft", "eyeBrowLeftDown", "eyeBrowRightDown", "eyeBrowLeftUp", "eyeBrowRightUp",
    "mouthOpen",     "mouthRound", "eyeRightClose",  "eyeLeftClose",     "mouthNasty"};

// The OBJ files of a folder rig, as load_rig reads them.
struct RigFolder {
  RigSource source = RigSource::kObjFolder;
  std::filesystem::path neutral;
  std::vector<std::string> names;                   // one per expression, unique
  std::vector<std::filesystem::path> expressions;   // same order as names
  std::filesystem::path landmarks;                  // built-in landmark file (ICT vertex_indices.json), or empty
};

// Sorts out a folder of OBJs:
//   ICT FaceKit (has generic_neutral_mesh.obj): expressions = every other *.obj except
//     identityNNN.obj, named by file stem, sorted by name; landmarks from vertex_indices.json.
//   Jeeliz (base.obj, and every other OBJ is morph_N.obj or morphN.obj): expressions in N order,
//     named by kJeelizMorphNames (N > 10 by stem).
//   Otherwise the neutral is the folder's only OBJ, else neutral.obj, else base.obj, else the one
//     OBJ whose stem contains "neutral" (any case); every other OBJ is an expression named by
//     stem, sorted by name.
// Errors: not a folder, no OBJ, no neutral to be found (the message lists what was looked for),
// two files for one Jeeliz morph.
Result<RigFolder> scan_rig_folder(const std::filesystem::path& folder);

struct LoadRigOptions {
  // A landmark file (landmarks_json.h format) that replaces any other landmarks.
  std::filesystem::path landmarks;
  // Threads for reading expression OBJs; 0 = the hardware's count, at most 4.
  int threads = 0;
  // glTF only: read just the meshes with these node or mesh names (read_gltf's `only`); set for
  // another input, an error.
  std::vector<std::string> meshes;
  // Where load_rig says what of the input it left out without failing (an OBJ's missing material
  // library or texture, a glTF material's extensions); null: not said.
  std::vector<std::string>* notes = nullptr;
  // glTF only: where the rig's vertices came from (read_gltf's `origin`, for write_gltf_scene);
  // null: not kept. Cleared for another input.
  GltfOrigin* gltf_origin = nullptr;
};

// Loads a rig from a .glb/.gltf, an .obj, or a folder (see scan_rig_folder). Landmarks, first
// found wins: options.landmarks; a sidecar next to the input (FILE's folder / "<stem>.landmarks.json"
// or "<name>.landmarks.json"; a folder's "landmarks.json"); the landmarks in the file itself
// (glTF extras, ICT vertex_indices.json); none. An expression whose vertex count differs from the
// neutral's is an error naming both files and both counts. The result passes validate_rig.
// `source`, when given, receives what was found.
Result<Rig> load_rig(const std::filesystem::path& path, const LoadRigOptions& options = {},
                     RigSource* source = nullptr);

// A neutral OBJ plus expression OBJs of the same topology (same vertex order); deltas are
// expression - neutral. Expression files are read in `threads` parallel threads (0 = auto).
// `notes` as LoadRigOptions::notes.
// Precondition: names.size() == expressions.size(), names unique.
Result<Rig> load_obj_rig(const std::filesystem::path& neutral, const std::vector<std::string>& names,
                         const std::vector<std::filesystem::path>& expressions, int threads = 0,
                         std::vector<std::string>* notes = nullptr);

// Named per-vertex displacements that are not expressions (ICT identity modes).
struct ShapeSet {
  std::vector<std::string> names;
  std::vector<MatrixX3f> deltas;  // each #V x 3, from the generic neutral, file units (cm for ICT)
};

// ICT FaceKit's identity modes: identityNNN.obj - generic_neutral_mesh.obj, in NNN order, named
// by stem ("identity000"...). A new person is neutral + sum_k w_k * deltas[k], w_k ~ N(0, 1).
// Error if the folder has no generic_neutral_mesh.obj or no identity files.
Result<ShapeSet> load_ict_identities(const std::filesystem::path& folder, int threads = 0);

// Saves by extension: .glb / .gltf write the whole rig (gltf.h); .obj writes the neutral mesh
// only (OBJ has no blendshapes; landmarks and expressions are not written). Atomic: a failed
// save leaves nothing at `path`.
Status save_rig(const Rig& rig, const std::filesystem::path& path);

}  // namespace facexfer::io
