#include "kernels/knn_relabel.h"

#include "shaders/knn_relabel.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_vertices;
  int32_t k;
};
}  // namespace

Result<KnnRelabel> KnnRelabel::create(const vk::Device& device) {
  FX_ASSIGN_OR_RETURN(auto p, vk::ComputePipeline::create(
                                  device, {"knn_relabel", spirv::knn_relabel, 5, sizeof(Push), {kLocalSize}}));
  return KnnRelabel(std::move(p));
}

Status KnnRelabel::record(vk::Commands& commands, const Buffers& b, uint32_t num_vertices, int32_t k) const {
  return commands.dispatch(pipeline_, {b.offsets, b.neighbors, b.labels_in, b.labels_out, b.changed},
                           Push{num_vertices, k}, vk::group_count(num_vertices, kLocalSize));
}

Status knn_relabel(const vk::Device& device, std::vector<int32_t>& labels, const Csr& neighbors, const MatrixX3f& V,
                   int32_t k, ref::KnnRelabelStats* stats, int32_t passes_per_submit) {
  ref::KnnRelabelStats local;
  const auto n = static_cast<uint32_t>(labels.size());
  int64_t unlabelled_before = 0;
  for (int32_t l : labels) unlabelled_before += l < 0 ? 1 : 0;
  FX_ASSIGN_OR_RETURN(KnnRelabel kernel, KnnRelabel::create(device));
  FX_ASSIGN_OR_RETURN(auto off, device.create_buffer_from(std::span<const int32_t>(neighbors.offsets)));
  FX_ASSIGN_OR_RETURN(auto nbr, device.create_buffer_from(std::span<const int32_t>(neighbors.items)));
  vk::Buffer ping[2];
  FX_ASSIGN_OR_RETURN(ping[0], device.create_buffer_from(std::span<const int32_t>(labels)));
  FX_ASSIGN_OR_RETURN(ping[1], device.create_buffer(labels.size() * sizeof(int32_t)));
  FX_ASSIGN_OR_RETURN(auto changed, device.create_buffer(sizeof(uint32_t)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  int current = 0;  // the buffer holding the latest labels
  const int32_t batch = std::max(passes_per_submit, 1);
  while (true) {
    FX_RETURN_IF_ERROR(cmd.begin());
    cmd.fill(changed, 0);
    for (int32_t i = 0; i < batch; ++i) {
      FX_RETURN_IF_ERROR(kernel.record(cmd, {&off, &nbr, &ping[current], &ping[1 - current], &changed}, n, k));
      current = 1 - current;
    }
    FX_RETURN_IF_ERROR(cmd.submit_and_wait());
    local.passes += batch;
    uint32_t count = 0;
    FX_RETURN_IF_ERROR(device.download(changed, &count, sizeof(count)));
    if (count == 0 || n == 0) break;
  }
  FX_RETURN_IF_ERROR(device.read_into(ping[current], std::span<int32_t>(labels)));
  int64_t unlabelled_after = 0;
  for (int32_t l : labels) unlabelled_after += l < 0 ? 1 : 0;
  local.by_neighbors = unlabelled_before - unlabelled_after;
  local.by_nearest = ref::label_by_nearest(labels, V);
  if (stats) *stats = local;
  return ok_status();
}

}  // namespace facexfer::kernels
