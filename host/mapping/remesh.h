// Ground truth across topologies (DESIGN §5): a mesh resampled to another topology and
// resolution, with every new vertex's true place on the original (triangle + barycentrics), and
// landmarks placed on any mesh from known 3D positions. Used by the mapping tests and by the
// evaluation (`facexfer evaluate`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/mesh.h"

namespace facexfer::mapping {

struct RemeshOptions {
  // A jittered grid of ray directions from `center`: uniform in azimuth (around +Y, 0 = +Z, the
  // face) and in the sine of the elevation (so equal areas of the sphere get equal counts),
  // between min_sin and max_sin (the poles, where the grid degenerates, are left out).
  int azimuth_steps = 100;
  int elevation_steps = 50;
  double min_sin = -0.92, max_sin = 0.97;
  double jitter = 0.35;  // of a grid cell, uniform in [-jitter, jitter] on both axes
  uint32_t seed = 1;
  bool auto_center = true;  // centre of the kept triangles' bounding box
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
};

struct Remeshed {
  Mesh mesh;                           // the new mesh (counter-clockwise from outside)
  std::vector<int32_t> true_triangle;  // #V' triangle of the original mesh each new vertex lies on
  MatrixX3f true_bary;                 // #V' x 3 its barycentric coordinates there
};

// Resamples the surface made of the triangles of `mesh` with keep[t] != 0 (#F entries; empty =
// all): each grid direction's ray from the centre takes its farthest hit (the outer surface,
// so eye and mouth openings, nostrils and the inside of the ears are skipped, as a scan would),
// and each grid cell whose four rays hit becomes two triangles (the grid wraps around in
// azimuth). Rays that miss leave holes; a hit on no such cell is dropped (no loose vertices). Errors: no kept triangle, or fewer than 3 hits.
Result<Remeshed> remesh_by_rays(const Mesh& mesh, const std::vector<char>& keep, const RemeshOptions& options);

// The closest surface point of `mesh` to each row of `positions` (#L x 3), as landmarks
// (triangle + barycentrics; degenerate triangles skipped; ties: lowest triangle id).
Landmarks landmarks_at(const Mesh& mesh, const MatrixX3f& positions);

// A new ICT FaceKit person: generic_neutral_mesh.obj + sum_k weights[k] * (identity00k.obj -
// generic), the whole head with its landmarks (vertex_indices.json). weights.size() <= the
// number of identity files (5). Units cm.
Result<Rig> make_ict_person(const std::filesystem::path& ict_folder, const std::vector<float>& weights);

// The inverse of a resampling's truth (Remeshed::true_triangle / true_bary): for each vertex of
// `original`, the triangle of `resampled` whose true image (the flat triangle through its three
// corners' true places on `original`) passes nearest to it, and the barycentrics of the closest
// point on that image (ties: the lowest id). An image reaches `relative` times its longest edge
// (a flat triangle's chord stands off a curved surface by a fraction of its size); triangle -1
// where no image reaches the vertex: the parts the resampling did not keep or see (eyeballs, the
// inside of the mouth, the inner lids, what no ray hit). So a covered vertex's place on
// `resampled` has its true place (sum_k bary_k image_k) within that reach of it. A resampled
// vertex whose triangle is -1 (a mapping's point without a place) gives the triangles at it no
// image, and an image 16 times longer than the images' mean edge (a tear: corners that land far
// apart, as a mapping's may) reaches nothing. Preconditions: true_triangle and true_bary have a row per resampled vertex; relative > 0.
struct TruthInverse {
  std::vector<int32_t> triangle;  // #V of original: a triangle of resampled, or -1
  MatrixX3f bary;                 // #V x 3 (zero where triangle is -1)
  int64_t covered = 0;            // vertices with a triangle
};
TruthInverse invert_truth(const Mesh& original, const Mesh& resampled, const std::vector<int32_t>& true_triangle,
                          const MatrixX3f& true_bary, float relative);

// sum_k bary(i, k) * V[F(triangle[i], k)] for each i.
MatrixX3f surface_points(const Mesh& mesh, const std::vector<int32_t>& triangle, const MatrixX3f& bary);

}  // namespace facexfer::mapping
