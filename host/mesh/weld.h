// Seam copies as one vertex. Exporters split a mesh along its UV seams, hard edges and material
// borders, each piece with its own copy of the border's vertices (any glTF; Blender writes a
// flat-shaded OBJ import face by face). Every step that follows the surface along its edges
// (the mapping's KNN labels, tear fill, smoothing) or reads a vertex normal sees such a copy
// as a border, and each copy of one point then moves its own way: the morphs tear the mesh
// open at its seams. The stages work on the welded mesh and give every copy its vertex's result.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer {

struct Weld {
  std::vector<int32_t> to_welded;  // #V: each vertex's welded vertex, in [0, #Vw)
  std::vector<int32_t> first;      // #Vw: the lowest vertex of each welded vertex (ascending)

  // Vertices that are copies of a lower one (0: nothing welded).
  int64_t copies() const { return static_cast<int64_t>(to_welded.size()) - static_cast<int64_t>(first.size()); }
  // The welded mesh: V the rows of `first`, F the same triangles (row for row) on welded
  // vertices. Nothing else of the mesh (UVs, colours, materials, groups) is carried.
  Mesh welded(const Mesh& mesh) const;
  // A per-vertex field (#V rows) on the welded vertices: each one's `first` row.
  MatrixX3f restrict(const MatrixX3f& field) const;
  // A welded field (#Vw rows) back on every vertex: each copy its welded vertex's row.
  MatrixX3f expand(const MatrixX3f& welded_field) const;
};

// The vertices at one position: positions rounded to a grid of `tolerance` x the bounding box
// diagonal (exact copies always meet), as runs (Csr: run r's vertices, ascending, are
// items[offsets[r] .. offsets[r + 1]); every vertex in one run, most alone). What
// welded_components joins and weld_coincident welds.
Csr coincident_runs(const Mesh& mesh, double tolerance);

// Vertices at one position (coincident_runs at kSeamWeldTolerance) are welded when
// `may_weld(a, b)` says so (a < b; null: always). A group of copies that may not all be welded
// splits, each vertex joining the first earlier one of its group it may weld with.
constexpr double kSeamWeldTolerance = 1e-6;
Weld weld_coincident(const Mesh& mesh, const std::function<bool(int32_t, int32_t)>& may_weld = {});

}  // namespace facexfer
