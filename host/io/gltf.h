// glTF 2.0 (.gltf with embedded buffers, or binary .glb) for rigs: one mesh, one morph target per
// blendshape, one triangle primitive per material (one in all for a mesh without materials).
//
// What write_gltf puts in the file (and read_gltf takes back):
//   POSITION, NORMAL    float VEC3; normals are area-weighted vertex normals of the neutral
//   TEXCOORD_0          float VEC2, v flipped (glTF's origin is top-left, OBJ's bottom-left)
//   COLOR_0             float VEC3, when the mesh has vertex colours
//   _FACEXFER_VERTEX    float SCALAR (integers; glTF forbids uint32 attributes), only when UV
//                       seams split vertices: glTF vertex i came from
//                       mesh vertex _FACEXFER_VERTEX[i]. glTF vertices 0..#V-1 are the mesh's
//                       own vertices in order; seam copies follow. So vertex indices (landmarks)
//                       mean the same thing in the file and in the Mesh.
//   indices             uint16 when they fit, else uint32; per primitive, its triangles of Mesh::F
//   targets[k].POSITION blendshape k's deltas; a sparse accessor (only the moving vertices)
//                       when that is smaller than the dense one
//   materials           Mesh::materials (metallic-roughness, textures through TEXCOORD_0, the
//                       extensions a glTF input's material kept, listed in extensionsUsed), their
//                       images embedded as they are (PNG, JPEG). The primitives share every
//                       vertex attribute and target accessor and differ in indices and material.
//                       Their triangles are the mesh's grouped by material in the order the
//                       materials first appear (a mesh whose materials come in runs keeps its
//                       triangle order; otherwise the file's order is that grouping, landmarks
//                       and polygons renumbered with it)
//   mesh.extras.targetNames            the blendshape names (three.js, Blender, Babylon read it)
//   mesh.extras.facexfer.landmarks     the 68 landmarks, the sidecar format of landmarks_json.h
//   mesh.extras.facexfer.polygons      the polygon split, run-length: [size, count, size, ...]
// Groups are not written (they come back as one per material). Skins, cameras, lights and
// animations of third-party files are not read into the rig (transfer/gltf_animation.h reads
// weights); write_gltf_scene writes such a file back whole with new morph targets.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace tinygltf {
class Model;
struct Mesh;
}  // namespace tinygltf

namespace facexfer::io {

struct GltfWriteOptions {
  bool allow_sparse = true;  // false: every target dense (for readers without sparse support)
};

// What a write produced, for summaries and tests.
struct GltfWriteStats {
  int64_t gltf_vertices = 0;   // #V plus the seam copies
  int sparse_targets = 0;      // targets written as sparse accessors
  int dense_targets = 0;
  int64_t bytes = 0;           // file size
};

// Writes `rig` to `path`: binary GLB for ".glb", JSON with base64-embedded buffers for ".gltf"
// (any other extension is an error). Atomic: on failure nothing is left at `path`.
// Precondition: validate_rig(rig) is ok (checked; an invalid rig is an error, not a bad file).
Status write_gltf(const Rig& rig, const std::filesystem::path& path, const GltfWriteOptions& options = {},
                  GltfWriteStats* stats = nullptr);
// The file's bytes, GLB when `binary`, else .gltf JSON; `name` prefixes messages.
Result<std::string> encode_gltf(const Rig& rig, bool binary, const std::string& name,
                                const GltfWriteOptions& options = {}, GltfWriteStats* stats = nullptr);

// Reads a .glb or .gltf (told apart by the GLB magic, not the extension) as one rig:
//  - every mesh the default scene places (a head whose eyes or teeth are their own objects), at
//    its node's world transform (a skinned mesh's positions as they are; a file without nodes:
//    mesh 0), and every primitive of each (an exporter writes one per material; primitives
//    sharing a POSITION accessor share their vertices), one after the other. With more than one
//    primitive in all, each is a group named by its node (with several meshes) and material;
//  - positions, triangles (TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN; indices of any unsigned
//    type, or none = non-indexed), TEXCOORD_0, COLOR_0 (a primitive without them beside others
//    with them: (0, 0) and white);
//  - every morph target's POSITION (dense or sparse; without POSITION: all-zero deltas), named by
//    mesh.extras.targetNames (else "target_N"), matched across meshes by name (a mesh without
//    one does not move under it), turned and scaled with its node. Primitives of one mesh with
//    different numbers of targets are an error (glTF requires the same);
//  - what write_gltf adds (polygons, landmarks), from a file of one mesh.
//  - Materials: each primitive's material as Mesh::materials (face_material per triangle), with
//    the PNG and JPEG images its textures use, kept encoded. Left out with a note: a texture
//    through another UV set than TEXCOORD_0, an image in another format or not found, texture
//    extensions (KHR_texture_transform) and material extensions that name a texture. A
//    material's other extensions (KHR_materials_emissive_strength, _ior, ...) are kept as they
//    are and written back.
// Accessors may be float or (normalised) integers, interleaved or not. External .bin files and
// images are read relative to the file's folder; images are not decoded. The result passes
// validate_rig.
// `only`, when not empty: just the meshes whose node or mesh name it lists (a full-body
// character's head and eyes); a name that matches none is an error listing the file's meshes.
// `notes`, when given, receives what of the materials was left out (see Materials above).
// `origin`, when given, receives where the rig's vertices came from (for write_gltf_scene).
struct GltfOrigin {
  struct Block {  // the primitives of one placed mesh that share a POSITION accessor
    int mesh = -1;      // index into the file's meshes
    int position = -1;  // the POSITION accessor
    Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();  // its node's world transform's linear part
    std::vector<int32_t> vertex;  // per glTF vertex of the accessor: the rig's vertex
  };
  std::vector<Block> blocks;
  int skins = 0;       // the file's skins
  int left_out = 0;    // meshes the scene places that were not read (`only`)
};
Result<Rig> read_gltf(const std::filesystem::path& path, const std::vector<std::string>& only = {},
                      std::vector<std::string>* notes = nullptr, GltfOrigin* origin = nullptr);
// The same from bytes in memory; `base_dir` is where external buffers and images are looked up.
Result<Rig> decode_gltf(std::string_view bytes, const std::string& name, const std::filesystem::path& base_dir,
                        const std::vector<std::string>& only = {}, std::vector<std::string>* notes = nullptr,
                        GltfOrigin* origin = nullptr);

// What write_gltf_scene did, for messages and tests.
struct GltfSceneStats {
  int meshes = 0;               // meshes given the morph targets
  int dropped_channels = 0;     // animation channels of their old morph weights, dropped
  int padded_channels = 0;      // ... kept, their keyframes given a zero weight for each new target
  bool landmarks = false;       // the rig's landmarks written into the mesh's extras.facexfer
  int64_t bytes = 0;            // file size
};
// The glTF file `input` written back whole to `output` (.glb or .gltf): its nodes, skins,
// materials, animations and other meshes as they were, and on the meshes `rig` was read from
// (read_gltf's `origin` of that file, the rig's vertices) the rig's morph targets (names and
// deltas, turned back into each mesh's own frame) in place of their own. A mesh whose own
// targets are the rig's first ones by name (its morph targets kept, the new ones after them:
// transfer::with_target_shapes) keeps its default weights, its nodes' weights and the animations
// of its weights, each given a zero weight for every new target; on the other meshes the weights
// start at zero and the animations of their old weights are dropped (their targets are gone;
// likewise a channel whose keyframes do not hold one weight per old target). A rig read from one
// mesh (one block) with landmarks has them written into that mesh's extras.facexfer.landmarks, as
// write_gltf writes them: read_gltf takes them back when it reads that mesh alone. For a game engine or
// Blender, the character comes back with its skeleton, skin and the rest of its body. External
// buffers and images are embedded. Errors: the rig does not fit `origin`, a mesh placed by two
// nodes (its one set of targets would have to serve both), `output`'s extension. Atomic.
// An animation of morph weights: one LINEAR sampler over `times` (seconds, strictly
// increasing, #frames); `weights` is #frames x #shapes in the rig's order.
struct GltfMorphAnimation {
  std::string name = "performance";
  std::vector<float> times;
  Eigen::MatrixXf weights;
};
// Adds `animation` to `model`, driving the "weights" of each of `nodes` (one channel each, one
// sampler shared). Errors (naming `what`): no frames, sizes that disagree with `shapes`, times
// not increasing or not finite, weights not finite.
Status add_gltf_morph_animation(tinygltf::Model& model, const std::vector<int>& nodes, const GltfMorphAnimation& animation,
                                size_t shapes, const std::string& what);
// `animation`, when given: also that animation of the morph weights on the meshes given them.
// `copied_from`, when not empty: the rig has vertices the file lacks, #V0.. copying vertex
// copied_from[i] (#V0 = the rig's vertices minus these), with triangles moved onto them
// (transfer::cut_mouth's cut); the mesh gets them, each glTF vertex a triangle now takes as a copy
// copied with all its attributes (skin weights, UVs), and those primitives' indices rewritten;
// with several meshes read, each mesh takes the copies of its own vertices. Error: no triangle of
// the file takes a copy (the rig's triangles are not the file's).
// `material_from`, when given: a mesh whose materials (and their images) the rig's meshes'
// primitives take, its first one on each (transfer --texture on a character without materials:
// the rig's neutral with the one material the texture made). Errors: a primitive of those meshes
// has a material of its own, or no TEXCOORD_0 to lay the texture with.
Status write_gltf_scene(const std::filesystem::path& input, const GltfOrigin& origin, const Rig& rig,
                        const std::filesystem::path& output, const GltfWriteOptions& options = {},
                        GltfSceneStats* stats = nullptr, const GltfMorphAnimation* animation = nullptr,
                        const std::vector<int32_t>& copied_from = {}, const Mesh* material_from = nullptr);

// For readers of the file's other parts (transfer::read_gltf_weights reads its animations), the
// pieces read_gltf is made of:
// the model as read_gltf loads it (GLB told apart by its magic, a truncated file named as such,
// images not decoded); errors name the file.
Status load_gltf_model(const std::filesystem::path& path, tinygltf::Model& model);
// Accessor `index` as `want` components per element, as read_gltf reads attributes: float or
// (normalised) integers, interleaved or not, sparse substitution included. `what` names the
// file and the data in messages.
Status read_gltf_accessor(const tinygltf::Model& model, int index, int want, std::vector<double>& out,
                          const std::string& what);
// A mesh's morph target names: its extras.targetNames, else its first primitive's; empty when
// there are none or an entry is not a string.
std::vector<std::string> gltf_target_names(const tinygltf::Mesh& mesh);
// For writers: appends `size` bytes to the model's buffer 0 (padded first to 4 bytes, as accessors
// of floats and uint32 need) as a new buffer view with `target` (0: none); returns its index.
// Precondition: the model has a buffer.
int append_gltf_buffer_view(tinygltf::Model& model, const void* bytes, size_t size, int target = 0);

}  // namespace facexfer::io
