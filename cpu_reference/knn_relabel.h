// CPU reference (the specification) of shaders/knn_relabel.comp: labels for the points that the
// classification left unlabelled (DESIGN §3, KNN relabel).
#pragma once

#include <cstdint>
#include <vector>

#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer::ref {

// One Jacobi pass over all vertices: out[v] = in[v] where in[v] >= 0; otherwise, when at least
// min(k, degree(v)) of v's direct neighbours are labelled in `in` (degree >= 1), out[v] = the
// label held by most of them (tie: the lowest label), else -1. Labels are >= 0, -1 = none.
// Returns how many vertices got a label. `in` and `out` are #V; `neighbors` is
// vertex_neighbors(F, #V). Integer-only, so the GPU pass agrees exactly.
int64_t knn_relabel_pass(const std::vector<int32_t>& in, std::vector<int32_t>& out, const Csr& neighbors, int32_t k);

// The whole relabel: passes until one labels nothing, then every vertex still unlabelled (a part
// with no labelled vertex, or one whose neighbours never reach k) takes the label of the nearest
// labelled vertex in 3D (Euclidean on V; ties: the lowest vertex id). When no vertex is labelled
// at all nothing changes. `labels` (#V) is updated in place.
struct KnnRelabelStats {
  int32_t passes = 0;             // passes run, the last labelling nothing
  int64_t by_neighbors = 0;       // vertices labelled by the passes
  int64_t by_nearest = 0;         // vertices labelled by the nearest labelled vertex
};
KnnRelabelStats knn_relabel(std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V, int32_t k);

// The nearest-labelled-vertex step alone (shared by the GPU path, which runs the passes on the
// device): returns how many vertices it labelled.
int64_t label_by_nearest(std::vector<int32_t>& labels, const MatrixX3f& V);

}  // namespace facexfer::ref
