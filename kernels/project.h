// GPU face of shaders/project.comp (CPU reference and contract: cpu_reference/project.h).
#pragma once

#include "cpu_reference/project.h"
#include "host/core/pipeline.h"

namespace facexfer::kernels {

class Project {
 public:
  static constexpr uint32_t kLocalSize = 64;
  static Result<Project> create(const vk::Device& device);

  // Buffers (tightly packed, see ref::ProjectProblem): points #N*3, normals #N*3, lists #N*3
  // (list, near map, far map per point), maps #maps*24, list offsets, list items, source V #Vs*3,
  // source F #Fs*3, source normals #Fs*3; out: triangle #N int32, floats #N*5 (bary a b c,
  // offset, distance); blend #N; chunk bases (base then group_base, 2 * (#lists+1)) and boxes
  // (chunk boxes then group boxes, (#chunks + #groups) * 6) of ref::ProjectChunks.
  struct Buffers {
    const vk::Buffer *points, *normals, *lists, *maps, *list_offsets, *list_items, *source_v, *source_f, *source_n;
    vk::Buffer *out_triangle, *out_floats;
    const vk::Buffer* blend;
    const vk::Buffer *chunk_base, *chunk_boxes;
  };
  // Reads the scalar parameters (cos2, tie tolerance, detour) of `problem` and the counts of
  // `chunks` (those packed into the chunk buffers).
  Status record(vk::Commands& commands, const Buffers& buffers, uint32_t num_points,
                const ref::ProjectProblem& problem, const ref::ProjectChunks& chunks) const;

 private:
  explicit Project(vk::ComputePipeline p) : pipeline_(std::move(p)) {}
  vk::ComputePipeline pipeline_;
};

// One shot, same contract as ref::project.
Status project(const vk::Device& device, const ref::ProjectProblem& problem, ref::ProjectResult& result);

}  // namespace facexfer::kernels
