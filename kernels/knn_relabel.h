// GPU face of shaders/knn_relabel.comp (CPU reference and contract: cpu_reference/knn_relabel.h).
#pragma once

#include <cstdint>
#include <vector>

#include "cpu_reference/knn_relabel.h"
#include "host/core/pipeline.h"
#include "host/mesh/adjacency.h"

namespace facexfer::kernels {

// The whole relabel: the passes on the GPU, each on its frontier as ref::knn_relabel runs them
// (one submission per pass: decide, apply, push; the host reads the two counts), then the
// nearest-labelled step on the CPU (ref::label_by_nearest). Labels and stats equal
// ref::knn_relabel's. `labels` (#V) is updated in place; `neighbors` is vertex_neighbors(F, #V).
Status knn_relabel(const vk::Device& device, std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V,
                   int32_t k, ref::KnnRelabelStats* stats);

}  // namespace facexfer::kernels
