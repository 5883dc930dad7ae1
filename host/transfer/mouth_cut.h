// Cutting a welded mouth open (`facexfer transfer --cut-mouth`): a target whose lips are one
// surface (a scan, a sculpt with the mouth closed: Lee Perry-Smith) cannot open its jaw without
// stretching that surface across the mouth. The cut splits the mesh along the inner lips, so
// that the lips part as the source's do; the mapping then keeps each lip to its own lip (the
// surface parts them: MappingOptions::lip_sides_by_surface).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/core/status.h"
#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

struct MouthCut {
  Mesh mesh;               // the input with the cut: its vertices first, in their order, then the copies
  Landmarks landmarks;     // the same points, the inner lips' (60-67 but the corners) on the cut
  std::vector<int32_t> path;         // the cut's vertices, mouth corner 60 to corner 64 (original ids)
  std::vector<int32_t> copied_from;  // for each appended vertex, the vertex it copies
  // The vertices on the cut's lower side at the upper side's places (ascending): the copies, and
  // on a mesh in pieces the lower pieces' own vertices there. MappingOptions::weld_apart: they
  // must not be welded to the upper side as seam copies.
  std::vector<int32_t> lower_side;
  std::vector<int32_t> uncut;        // path vertices left whole (their triangles are not two sides)
  bool already_open = false;         // nothing cut: the mesh parts the lips already
};

// The path: the shortest way along mesh edges from the vertex at landmark 60 through the
// vertices nearest the middles of the facing inner-lip landmarks (61/67, 62/66, 63/65) to the
// vertex at 64. Each path vertex but the two corners gets a copy; the triangles on the lower
// lip's side of the path (their centre below the path along the face's up, 57 -> 51) take it.
// Positions are unchanged, so the neutral looks the same; UVs (per corner), colours and groups
// follow the copies. The inner-lip landmarks move onto the cut's waypoints, each on its own lip's
// side (61-63 on the originals, 65-67 on the copies; as vertices if they were given as vertices):
// on a welded mouth the closest surface point to an upper inner-lip landmark can lie on the lower
// lip, and the mapping takes the lips' sides from where these lie along the surface.
// A mouth the mesh parts already (lips_parted below) is returned as it is, with already_open.
// A mesh in pieces (seam copies at one place, host/mesh/weld.h: a glTF's UV seams, a face-by-face
// export) is cut along its welded surface: a lower-side corner takes a copy of its vertex only
// where that vertex also serves the upper side.
// A path vertex whose triangles do not fall into two sides (on a hole's border, non-manifold)
// stays whole (`uncut`): the cut passes through it.
// Errors: no 68 landmarks, no way along the edges, a path that repeats a vertex, no path vertex
// with two sides.
Result<MouthCut> cut_mouth(const Mesh& mesh, const Landmarks& landmarks);

// A per-vertex field of the mesh before the cut (#V rows: positions, colours, a shape's
// displacements) on the cut mesh: its rows, then each copy with its vertex's row
// (MouthCut::copied_from).
MatrixX3f with_copies(const MatrixX3f& field, const std::vector<int32_t>& copied_from);

// Whether the mesh parts the lips: the way along its edges from the upper lip to the lower one
// is longer than half the mouth's width (60 to 64), as when it runs round a mouth corner. From
// 62's vertex to 66's (landmark_vertex), or between the quarter-way seeds of mapping::lip_seeds
// (LipSeeds::parted), which lie on their own lips even where 62 and 66 sit on one lip's rim.
// False on a welded mouth, where both are a few edges apart, and without 68 landmarks.
// `neighbors`: vertex_neighbors of the mesh. The overload without reads a mesh in pieces on its
// welded surface (its seams part nothing).
bool lips_parted(const Mesh& mesh, const Landmarks& landmarks, const Csr& neighbors);
bool lips_parted(const Mesh& mesh, const Landmarks& landmarks);

}  // namespace facexfer::transfer
