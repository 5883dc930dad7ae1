// CPU reference (the specification) of shaders/vertex_normals.comp.
#pragma once

#include "host/mesh/mesh.h"

namespace facexfer::ref {

// Area-weighted unit vertex normals: normalize(sum over incident triangles of cross(b-a, c-a)),
// summed in increasing triangle id. V: #V x 3, F: #F x 3 (indices in range, counter-clockwise
// seen from outside). Returns #V x 3; a vertex with no incident area gets (0, 0, 0).
MatrixX3f vertex_normals(const MatrixX3f& V, const MatrixX3i& F);

}  // namespace facexfer::ref
