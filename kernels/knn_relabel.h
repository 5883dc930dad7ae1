// GPU face of shaders/knn_relabel.comp (CPU reference and contract: cpu_reference/knn_relabel.h).
#pragma once

#include <cstdint>
#include <vector>

#include "cpu_reference/knn_relabel.h"
#include "host/core/pipeline.h"
#include "host/mesh/adjacency.h"

namespace facexfer::kernels {

class KnnRelabel {
 public:
  static constexpr uint32_t kLocalSize = 64;
  static Result<KnnRelabel> create(const vk::Device& device);

  // Buffers: offsets #V+1 int32, neighbours int32 (vertex_neighbors), labels in / out #V int32,
  // changed: one uint32 that each pass adds its count of newly labelled vertices to.
  struct Buffers {
    const vk::Buffer* offsets;
    const vk::Buffer* neighbors;
    const vk::Buffer* labels_in;
    vk::Buffer* labels_out;
    vk::Buffer* changed;
  };
  Status record(vk::Commands& commands, const Buffers& buffers, uint32_t num_vertices, int32_t k) const;

 private:
  explicit KnnRelabel(vk::ComputePipeline p) : pipeline_(std::move(p)) {}
  vk::ComputePipeline pipeline_;
};

// The whole relabel with the passes on the GPU (batches of `passes_per_submit` ping-pong passes
// until a batch labels nothing; passes after convergence change nothing, so the labels equal
// ref::knn_relabel's) and the nearest-labelled step on the CPU (ref::label_by_nearest).
// stats->passes counts the passes run, which may exceed the CPU's by up to one batch.
Status knn_relabel(const vk::Device& device, std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V,
                   int32_t k, ref::KnnRelabelStats* stats, int32_t passes_per_submit = 16);

}  // namespace facexfer::kernels
