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

// Shortest distances along mesh edges (each edge its length in V's units) from the nearest of
// `seeds`, for the vertices within `radius` of them; +infinity beyond it or out of reach. The
// search stops at the radius, so it costs what that neighbourhood holds. Preconditions:
// neighbors = vertex_neighbors of the mesh of V, seeds in [0, #V).
std::vector<float> edge_path_distances(const Csr& neighbors, const MatrixX3f& V, const std::vector<int32_t>& seeds,
                                       float radius);

}  // namespace facexfer
