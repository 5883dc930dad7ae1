// Compressed adjacency (CSR) of a triangle mesh, the form GPU kernels read: for vertex v its
// entries are items[offsets[v] .. offsets[v+1]). Built once per mesh on the CPU.
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/mesh.h"

namespace facexfer {

struct Csr {
  std::vector<int32_t> offsets;  // #V + 1, offsets[0] = 0
  std::vector<int32_t> items;    // offsets.back() entries
  int32_t size(int32_t v) const { return offsets[v + 1] - offsets[v]; }
};

// Triangles incident to each vertex, in increasing triangle id (a triangle that repeats a vertex
// is listed once for it). Precondition: F indices in [0, num_vertices).
Csr vertex_faces(const MatrixX3i& F, int64_t num_vertices);

// Distinct vertices sharing an edge with each vertex, in increasing vertex id.
Csr vertex_neighbors(const MatrixX3i& F, int64_t num_vertices);

}  // namespace facexfer
