// CPU reference (the specification) of shaders/project.comp: each target point carried into the
// source through its super-triangle's affine map, then the exact closest point on the source
// triangles that are candidates for it (DESIGN §3, project).
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer::ref {

// Candidates are scanned in chunks of this many consecutive list entries, each with the bounding
// box of its triangles: a chunk whose box is farther than what could still matter is skipped
// (ProjectChunks). The result is exactly that of scanning every candidate; only the work falls
// (on the 40k-vertex uniform ground-truth target the scalp and neck points scan ~16k triangles
// each).
constexpr int kProjectChunk = 8;
// Chunks are grouped in turn, this many consecutive ones per group with the union of their boxes:
// a long list (the ~16k triangles outside the face that points beyond every super-triangle
// scan) is ruled out a group at a time, not a box at a time.
constexpr int kProjectGroup = 8;

// Floats per region in ProjectProblem::maps: the 3 x 4 affine point map (row-major, 12), the
// 3 x 3 normal map (row-major, 9), 3 unused.
constexpr int kProjectMapStride = 24;

// The chunk boxes of a problem's candidate lists: list l's chunk k covers its entries
// [offsets[l] + k * kProjectChunk, ... + kProjectChunk) (the last one shorter) and is chunk
// base[l] + k; boxes holds 6 floats per chunk (min x, y, z, max x, y, z of the corners of its
// non-degenerate triangles; an all-degenerate chunk gets an empty box, min > max, never scanned).
// Groups likewise: list l's group g covers its chunks [g * kProjectGroup, (g + 1) * kProjectGroup)
// and is group group_base[l] + g, its box the union of theirs.
struct ProjectChunks {
  std::vector<int32_t> base;        // #lists + 1
  std::vector<float> boxes;         // #chunks * 6
  std::vector<int32_t> group_base;  // #lists + 1
  std::vector<float> group_boxes;   // #groups * 6
  // For the CPU's vector loops (ProjectLoops): per chunk 12 * kProjectChunk floats, the corner
  // coordinates a.x, a.y, a.z, b.x, ..., c.z of its entries' triangles and their source_normals
  // x, y, z, each kProjectChunk wide (lanes past the list's end zero: degenerate). The GPU
  // kernel reads the mesh instead.
  std::vector<float> corners;
};
// Everything project reads. Built by host/mapping/build_mapping.cpp; the kernel takes the same.
struct ProjectProblem {
  MatrixX3f points;   // #N x 3 target positions (target mesh units)
  MatrixX3f normals;  // #N x 3 target vertex normals (any length; zero: no direction)
  // #N: the candidate list of each point.
  std::vector<int32_t> list;
  // #N: the two maps that carry each point, blended: q = q_far + blend * (q_near - q_far) with
  // q_near = maps[near_map] p and q_far = maps[far_map] p (the same for the normal). blend = 1
  // uses near_map alone.
  std::vector<int32_t> near_map, far_map;
  std::vector<float> blend;
  // #maps * kProjectMapStride: per map, q = M p + t (target mesh -> source mesh coordinates) and
  // the normal map (M^-T), which carries a target normal into the source.
  std::vector<float> maps;
  // The candidate lists (#lists = offsets.size() - 1): source triangle ids, each once per list,
  // in any order. The order changes only the work, not the result (the tie rule below names ids):
  // build_mapping puts each list in the Morton order of the triangles' centroids, so that a chunk
  // covers a compact patch and its box rules it out for most points.
  Csr candidates;
  // Their chunk boxes (project_chunks); empty: project builds them.
  ProjectChunks chunks;
  MatrixX3f source_V;        // #Vs x 3
  MatrixX3i source_F;        // #Fs x 3
  MatrixX3f source_normals;  // #Fs x 3 unnormalised triangle normals cross(b - a, c - a); a zero
                             // one marks a degenerate triangle, never a candidate
  // Normal agreement: a candidate t needs dot(m, n_t) > 0 and
  // dot(m, n_t)^2 >= cos2 * |m|^2 |n_t|^2 (m: the carried point normal), i.e. an angle below
  // acos(sqrt(cos2)). The agreeing candidates are used unless none agrees or the nearest of them
  // is too far compared with the nearest of all (squared distances: best_agreeing >
  // detour_factor2 * best_all + detour_add2), when all candidates are: a normal that is off (a
  // sliver of a coarse target, a grazing scan) must not send a point to the far side of the head.
  float cos2 = 0;
  float detour_factor2 = 4;
  float detour_add2 = 0;
  // Tie rule: of the candidates whose squared distance is <= (the smallest) + tie_tolerance, the
  // lowest triangle id. An absolute tolerance in squared source units,
  // so that points equally near two triangles in exact arithmetic (a shared edge or vertex) pick
  // the same one on CPU and GPU despite the divisions' rounding.
  float tie_tolerance = 0;
};

// with_corners: also ProjectChunks::corners (the CPU's vector loops read them; the GPU kernel
// does not, and project falls back to its plain loops without them).
ProjectChunks project_chunks(const ProjectProblem& problem, bool with_corners = true);

// The pruning rule both the CPU reference and the shader apply, with the same float operations:
// the squared distance from q to the box (0 inside), and whether a chunk at that distance can be
// skipped against `limit` (a squared distance no candidate beyond can matter for). The margin
// (1e-4 relative plus the tie tolerance) keeps a chunk whose nearest triangle is at the limit
// in float rounding from being skipped.
float box_distance2(const float* box, const Eigen::Vector3f& q);
inline bool skip_chunk(float box_d2, float limit, float tie_tolerance) {
  return box_d2 > limit + limit * 1e-4f + tie_tolerance;
}

struct ProjectResult {
  std::vector<int32_t> triangle;  // #N source triangle (-1: empty candidate list)
  MatrixX3f bary;                 // #N x 3 barycentric coordinates of the foot point on it
  std::vector<float> offset;      // #N signed distance from the foot point along the unit normal
  std::vector<float> distance;    // #N |q - foot| (q: the carried point)
};

// Unnormalised triangle normals cross(b - a, c - a), #F x 3, each component computed as
// e1.y*e2.z - e1.z*e2.y etc. in float.
MatrixX3f triangle_cross_normals(const MatrixX3f& V, const MatrixX3i& F);

// Closest point on triangle (a, b, c) to p: Ericson, Real-Time Collision Detection §5.1.5,
// returning the barycentric weights of a, b, c. Precondition: a non-degenerate triangle.
Eigen::Vector3f closest_point_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                          const Eigen::Vector3f& c, Eigen::Vector3f* bary);

// Which loops project runs. kPlain: one candidate at a time through closest_point_on_triangle
// (the text of the specification). kFastest: on x86-64 CPUs with AVX2, a chunk's 8 candidates
// at once, every Voronoi region's formula in each lane and the first region that holds picked,
// the same float operations as closest_point_on_triangle lane for lane (no FMA); the plain loops
// elsewhere. The two give the same bits (tested).
enum class ProjectLoops { kFastest, kPlain };
// Whether kFastest runs other loops than kPlain on this CPU.
bool project_simd_loops_available();

void project(const ProjectProblem& problem, ProjectResult& result, ProjectLoops loops = ProjectLoops::kFastest);

}  // namespace facexfer::ref
