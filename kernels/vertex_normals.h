// GPU face of shaders/vertex_normals.comp (CPU reference: cpu_reference/vertex_normals.h).
#pragma once

#include "host/core/pipeline.h"
#include "host/mesh/mesh.h"

namespace facexfer::kernels {

class VertexNormals {
 public:
  static constexpr uint32_t kLocalSize = 64;
  static Result<VertexNormals> create(const vk::Device& device);

  // Buffers, all tightly packed: positions #V*3 float, triangles #F*3 int32, incidence
  // offsets #V+1 int32 and items (host/mesh/adjacency.h vertex_faces), normals #V*3 float (out).
  struct Buffers {
    const vk::Buffer* positions;
    const vk::Buffer* triangles;
    const vk::Buffer* offsets;
    const vk::Buffer* incident;
    vk::Buffer* normals;
  };
  Status record(vk::Commands& commands, const Buffers& buffers, uint32_t num_vertices) const;

 private:
  explicit VertexNormals(vk::ComputePipeline p) : pipeline_(std::move(p)) {}
  vk::ComputePipeline pipeline_;
};

// One shot: uploads V and F, runs the kernel, returns #V x 3 normals (same contract as
// ref::vertex_normals).
Result<MatrixX3f> vertex_normals(const vk::Device& device, const MatrixX3f& V, const MatrixX3i& F);

}  // namespace facexfer::kernels
