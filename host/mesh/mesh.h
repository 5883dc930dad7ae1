// The mesh and rig types every stage speaks (DESIGN §1). Plain data, Eigen row-major matrices so
// that a matrix maps straight onto a GPU buffer (#V x 3 floats, tightly packed).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products: used by nearly every stage
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "host/core/status.h"

namespace facexfer {

using MatrixX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX2f = Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A named set of vertices: an OBJ group/object, a connected component, or a user group.
struct VertexGroup {
  std::string name;
  std::vector<int32_t> vertices;  // sorted, unique, each in [0, #V)
};

// A texture image as its file holds it: PNG or JPEG bytes, never decoded here (glTF's core
// formats; an input's other formats are left out where it is read).
struct TextureImage {
  std::string name;       // the file's or the glTF image's name, for messages and the output
  std::string mime_type;  // "image/png" or "image/jpeg"
  std::string bytes;
};

// One texture slot of a material: an image of Mesh::images read through TEXCOORD_0 (the UVs),
// with glTF's sampler settings (0 = unset: the viewer's default; wrap 10497 = REPEAT).
struct TextureSlot {
  int32_t image = -1;  // index into Mesh::images; -1 = no texture
  int mag_filter = 0, min_filter = 0;
  int wrap_s = 10497, wrap_t = 10497;
  float scale = 1.0f;  // normal map: normal scale; occlusion: strength; otherwise unused
  bool empty() const { return image < 0; }
};

// A surface material as glTF 2.0's metallic-roughness model describes it (defaults are glTF's).
// OBJ/MTL materials are converted on read (io/obj.h says how).
struct Material {
  std::string name;
  std::array<float, 4> base_color{1, 1, 1, 1};  // linear RGBA
  float metallic = 1.0f, roughness = 1.0f;
  std::array<float, 3> emissive{0, 0, 0};
  TextureSlot base_color_texture, metallic_roughness_texture, normal_texture, occlusion_texture, emissive_texture;
  std::string alpha_mode = "OPAQUE";  // OPAQUE, MASK or BLEND
  float alpha_cutoff = 0.5f;
  bool double_sided = false;
  // A glTF material's extensions that name no texture (KHR_materials_emissive_strength, _ior,
  // _specular factors), as JSON text {"NAME": {...}, ...}, written back as they came; "" = none.
  std::string gltf_extensions;

  // The five texture slots, in the order above, for code that treats them alike.
  std::array<TextureSlot*, 5> slots() {
    return {&base_color_texture, &metallic_roughness_texture, &normal_texture, &occlusion_texture, &emissive_texture};
  }
  std::array<const TextureSlot*, 5> slots() const {
    return {&base_color_texture, &metallic_roughness_texture, &normal_texture, &occlusion_texture, &emissive_texture};
  }
};

struct Mesh {
  MatrixX3f V;  // #V x 3 positions (file units; ICT FaceKit is in cm)
  MatrixX3i F;  // #F x 3 triangles, counter-clockwise seen from outside, indices into V

  // Polygons as the user gave them: triangle t came from polygon face_polygon[t]; polygon p has
  // polygon_sizes[p] corners. A triangle mesh has face_polygon[t] == t and all sizes 3. Quads and
  // n-gons are fan-split from their first corner, in order, so the split can be undone.
  std::vector<int32_t> face_polygon;  // #F
  std::vector<int32_t> polygon_sizes;  // #P

  // Optional per-corner texture coordinates (libigl's TC/FTC): corner c of triangle t uses
  // UV.row(FUV(t, c)). Empty when the file has none.
  MatrixX2f UV;   // #UV x 2
  MatrixX3i FUV;  // #F x 3, or empty

  MatrixX3f C;  // optional #V x 3 vertex colours in [0,1], or empty

  std::vector<VertexGroup> groups;  // OBJ groups/objects, in file order

  // Optional surface materials: triangle t is drawn with materials[face_material[t]] (-1: none).
  // face_material is empty, or #F. The images are the materials' textures.
  std::vector<Material> materials;
  std::vector<int32_t> face_material;
  std::vector<TextureImage> images;

  int64_t num_vertices() const { return V.rows(); }
  int64_t num_faces() const { return F.rows(); }
  bool has_uv() const { return FUV.rows() == F.rows() && F.rows() > 0 && UV.rows() > 0; }
  bool has_colors() const { return C.rows() == V.rows() && V.rows() > 0; }
  bool has_materials() const { return !materials.empty() && face_material.size() == static_cast<size_t>(F.rows()); }
};

// The 68 points of the iBUG / Multi-PIE convention (jaw 0-16, brows 17-26, nose 27-35,
// eyes 36-47, outer lips 48-59, inner lips 60-67). Each is a surface point: a triangle with
// barycentric coordinates, or (triangle = -1) a vertex.
constexpr int kNumLandmarks = 68;

struct SurfacePoint {
  int32_t vertex = -1;    // >= 0: exactly this vertex
  int32_t triangle = -1;  // >= 0: on this triangle at `bary`
  Eigen::Vector3f bary = Eigen::Vector3f::Zero();
};

struct Landmarks {
  std::vector<SurfacePoint> points;  // empty (none known) or kNumLandmarks
  bool empty() const { return points.empty(); }
};

// A per-vertex quantity X (#V x 3: positions, a displacement field) at a surface point of the
// mesh with triangles F: the vertex's row, or the barycentric blend of the triangle's corners.
Eigen::Vector3f value_at(const MatrixX3f& X, const MatrixX3i& F, const SurfacePoint& p);
// Position of a landmark on `mesh` (precondition: valid for that mesh, see validate_landmarks).
Eigen::Vector3f landmark_position(const Mesh& mesh, const SurfacePoint& p);
// #L x 3 positions of all landmarks.
MatrixX3f landmark_positions(const Mesh& mesh, const Landmarks& landmarks);
// The vertex a landmark stands for: its own, or the corner of its triangle that weighs most (the
// first of equal weights). Same precondition.
int32_t landmark_vertex(const Mesh& mesh, const SurfacePoint& p);

// A rig: a neutral mesh plus named blendshapes, each a per-vertex displacement (#V x 3) from
// the neutral, plus the 68 landmarks on the neutral when known.
struct Rig {
  Mesh neutral;
  std::vector<std::string> names;  // one per blendshape, unique
  std::vector<MatrixX3f> deltas;   // one per blendshape, each #V x 3 (same rows as neutral.V)
  Landmarks landmarks;

  size_t num_shapes() const { return deltas.size(); }
  // Neutral plus weight * blendshape k.
  MatrixX3f shape(size_t k, float weight = 1.0f) const { return neutral.V + weight * deltas[k]; }
};

// Checks the invariants above (finite coordinates, indices in range, sizes consistent). `what`
// names the source in the message ("face.obj").
Status validate_mesh(const Mesh& mesh, const std::string& what);
Status validate_landmarks(const Mesh& mesh, const Landmarks& landmarks, const std::string& what);
Status validate_rig(const Rig& rig, const std::string& what);

// Connected components over shared vertices: component id per vertex (0-based, numbered by the
// lowest vertex in each), and the count. Isolated vertices form their own component.
std::vector<int32_t> connected_components(const Mesh& mesh, int32_t* count);

// The same, with vertices at one position also joined: a mesh cut along its UV or material
// seams (each piece with its own copies of the seam vertices, as exporters write them) is one
// part, not hundreds. Positions are compared after rounding to a grid of `tolerance` x the
// bounding box diagonal; exact copies always meet.
std::vector<int32_t> welded_components(const Mesh& mesh, double tolerance, int32_t* count);

// Axis-aligned bounds of V (precondition: #V > 0).
struct Bounds {
  Eigen::Vector3f min, max;
};
Bounds bounds(const MatrixX3f& V);

}  // namespace facexfer
