#include "kernels/knn_relabel.h"

#include <algorithm>

#include "shaders/knn_relabel.spv.h"

namespace facexfer::kernels {

namespace {
constexpr uint32_t kLocalSize = 64;
constexpr uint32_t kBuffers = 8;
struct Push {
  uint32_t count;
  int32_t k;
  int32_t pass;
};
}  // namespace

Status knn_relabel(const vk::Device& device, std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V,
                   int32_t k, ref::KnnRelabelStats* stats) {
  ref::KnnRelabelStats local;
  const auto n = static_cast<uint32_t>(labels.size());
  std::vector<int32_t> work;
  for (uint32_t v = 0; v < n; ++v)
    if (labels[v] < 0) work.push_back(static_cast<int32_t>(v));
  vk::PipelineDesc spec{"knn_relabel_decide", spirv::knn_relabel, kBuffers, sizeof(Push), {kLocalSize, 0}};
  FX_ASSIGN_OR_RETURN(auto decide, vk::ComputePipeline::create(device, spec));
  spec.name = "knn_relabel_apply";
  spec.specialization = {kLocalSize, 1};
  FX_ASSIGN_OR_RETURN(auto apply, vk::ComputePipeline::create(device, spec));
  spec.name = "knn_relabel_push";
  spec.specialization = {kLocalSize, 2};
  FX_ASSIGN_OR_RETURN(auto push, vk::ComputePipeline::create(device, spec));
  // Buffers are never empty (a dummy entry when there is nothing to hold).
  const std::vector<int32_t> one(1, -1);
  FX_ASSIGN_OR_RETURN(auto off, device.create_buffer_from(std::span<const int32_t>(neighbors.offsets)));
  FX_ASSIGN_OR_RETURN(auto nbr, device.create_buffer_from(std::span<const int32_t>(
                                    neighbors.items.empty() ? one : neighbors.items)));
  FX_ASSIGN_OR_RETURN(auto lab, device.create_buffer_from(std::span<const int32_t>(labels.empty() ? one : labels)));
  vk::Buffer lists[2];
  FX_ASSIGN_OR_RETURN(lists[0], device.create_buffer_from(std::span<const int32_t>(work.empty() ? one : work)));
  FX_ASSIGN_OR_RETURN(lists[1], device.create_buffer(std::max<size_t>(n, 1) * sizeof(int32_t)));
  FX_ASSIGN_OR_RETURN(auto decided, device.create_buffer(std::max<size_t>(work.size(), 1) * sizeof(int32_t)));
  const std::vector<int32_t> no_stamp(std::max<size_t>(n, 1), 0);
  FX_ASSIGN_OR_RETURN(auto stamp, device.create_buffer_from(std::span<const int32_t>(no_stamp)));
  FX_ASSIGN_OR_RETURN(auto counters, device.create_buffer(2 * sizeof(uint32_t)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  auto count = static_cast<uint32_t>(work.size());
  int current = 0;  // the list holding this pass's frontier
  while (true) {
    ++local.passes;
    uint32_t got[2] = {0, 0};  // next frontier's size, vertices labelled
    if (count > 0) {
      FX_RETURN_IF_ERROR(cmd.begin());
      cmd.fill(counters, 0);
      const Push p{count, k, local.passes};
      const uint32_t groups = vk::group_count(count, kLocalSize);
      for (const vk::ComputePipeline* pipe : {&decide, &apply, &push})
        FX_RETURN_IF_ERROR(cmd.dispatch(*pipe, {&off, &nbr, &lab, &lists[current], &lists[1 - current], &decided,
                                               &stamp, &counters},
                                        p, groups));
      FX_RETURN_IF_ERROR(cmd.submit_and_wait());
      FX_RETURN_IF_ERROR(device.download(counters, got, sizeof(got)));
    }
    if (got[1] == 0) break;
    local.by_neighbors += got[1];
    count = got[0];
    current = 1 - current;
  }
  if (n > 0) FX_RETURN_IF_ERROR(device.read_into(lab, std::span<int32_t>(labels)));
  local.by_nearest = ref::label_by_nearest(labels, V);
  if (stats) *stats = local;
  return ok_status();
}

}  // namespace facexfer::kernels
