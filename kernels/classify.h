// GPU face of shaders/classify.comp (CPU reference and contract: cpu_reference/classify.h).
#pragma once

#include <cstdint>
#include <vector>

#include "host/core/pipeline.h"
#include "host/mesh/mesh.h"

namespace facexfer::kernels {

class Classify {
 public:
  static constexpr uint32_t kLocalSize = 64;
  static Result<Classify> create(const vk::Device& device);

  // Buffers, tightly packed: points #N*3 float, corners #L*2 float, triangles #T*3 int32,
  // labels #N int32 (out), bary #N*3 float (out).
  struct Buffers {
    const vk::Buffer* points;
    const vk::Buffer* corners;
    const vk::Buffer* triangles;
    vk::Buffer* labels;
    vk::Buffer* bary;
  };
  Status record(vk::Commands& commands, const Buffers& buffers, uint32_t num_points, uint32_t num_triangles,
                float min_z) const;

 private:
  explicit Classify(vk::ComputePipeline p) : pipeline_(std::move(p)) {}
  vk::ComputePipeline pipeline_;
};

// One shot, same contract as ref::classify.
Status classify(const vk::Device& device, const MatrixX3f& points, float min_z, const MatrixX2f& corners,
                const MatrixX3i& triangles, std::vector<int32_t>& label, MatrixX3f& bary);

}  // namespace facexfer::kernels
