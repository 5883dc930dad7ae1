#include "kernels/transfer.h"

#include <algorithm>

#include "shaders/transfer.spv.h"

namespace facexfer::kernels {

namespace {
struct Push {
  uint32_t num_target;
  uint32_t num_source;
  uint32_t num_shapes;
};
}  // namespace

Result<Transfer> Transfer::create(const vk::Device& device) {
  FX_ASSIGN_OR_RETURN(auto p, vk::ComputePipeline::create(
                                  device, {"transfer", spirv::transfer, 6, sizeof(Push), {kLocalSize}}));
  return Transfer(std::move(p));
}

Status Transfer::record(vk::Commands& commands, const Buffers& b, uint32_t num_target, uint32_t num_source,
                        uint32_t num_shapes) const {
  return commands.dispatch(pipeline_, {b.corners, b.weights, b.region, b.maps, b.deltas, b.out},
                           Push{num_target, num_source, num_shapes}, vk::group_count(num_target, kLocalSize),
                           num_shapes);
}

Result<std::vector<MatrixX3f>> transfer(const vk::Device& device, const ref::TransferMap& map,
                                        const std::vector<MatrixX3f>& deltas) {
  FX_RETURN_IF_ERROR(ref::validate_transfer_map(map, "transfer map"));
  const int64_t nt = map.num_target_vertices(), ns = map.num_source_vertices;
  for (size_t s = 0; s < deltas.size(); ++s)
    if (deltas[s].rows() != ns)
      return error("transfer: expression " + std::to_string(s) + " has " + std::to_string(deltas[s].rows()) +
                   " rows, the source mesh " + std::to_string(ns));
  std::vector<MatrixX3f> out(deltas.size());
  if (deltas.empty() || nt == 0) {
    for (auto& d : out) d.setZero(nt, 3);
    return out;
  }
  const uint64_t range = device.info().max_storage_buffer_range;
  const uint64_t per_shape = static_cast<uint64_t>(std::max(nt, ns)) * 3 * sizeof(float);
  if (range != 0 && per_shape > range)
    return error("transfer: one expression needs " + std::to_string(per_shape) +
                 " bytes, more than the device's storage-buffer range (" + std::to_string(range) + ")");
  const size_t batch = std::min<uint64_t>({deltas.size(), range ? range / per_shape : deltas.size(), 65535});

  FX_ASSIGN_OR_RETURN(Transfer kernel, Transfer::create(device));
  std::vector<float> maps(map.maps.size() * 9);
  for (size_t r = 0; r < map.maps.size(); ++r) std::copy_n(map.maps[r].data(), 9, maps.begin() + 9 * r);
  FX_ASSIGN_OR_RETURN(auto corners,
                      device.create_buffer_from(std::span<const int32_t>(map.corners.data(), map.corners.size())));
  FX_ASSIGN_OR_RETURN(auto weights,
                      device.create_buffer_from(std::span<const float>(map.weights.data(), map.weights.size())));
  FX_ASSIGN_OR_RETURN(auto region, device.create_buffer_from(std::span<const int32_t>(map.region)));
  FX_ASSIGN_OR_RETURN(auto maps_buf, device.create_buffer_from(std::span<const float>(maps)));
  FX_ASSIGN_OR_RETURN(auto in, device.create_buffer(batch * ns * 3 * sizeof(float)));
  FX_ASSIGN_OR_RETURN(auto result, device.create_buffer(batch * nt * 3 * sizeof(float)));
  FX_ASSIGN_OR_RETURN(auto cmd, vk::Commands::create(device));
  std::vector<float> staging(batch * ns * 3), back(batch * nt * 3);
  for (size_t first = 0; first < deltas.size(); first += batch) {
    const size_t count = std::min(batch, deltas.size() - first);
    for (size_t s = 0; s < count; ++s)
      std::copy_n(deltas[first + s].data(), ns * 3, staging.begin() + s * ns * 3);
    FX_RETURN_IF_ERROR(device.upload(in, staging.data(), count * ns * 3 * sizeof(float)));
    FX_RETURN_IF_ERROR(cmd.begin());
    FX_RETURN_IF_ERROR(kernel.record(cmd, {&corners, &weights, &region, &maps_buf, &in, &result},
                                     static_cast<uint32_t>(nt), static_cast<uint32_t>(ns),
                                     static_cast<uint32_t>(count)));
    FX_RETURN_IF_ERROR(cmd.submit_and_wait());
    FX_RETURN_IF_ERROR(device.download(result, back.data(), count * nt * 3 * sizeof(float)));
    for (size_t s = 0; s < count; ++s) {
      out[first + s].resize(nt, 3);
      std::copy_n(back.begin() + s * nt * 3, nt * 3, out[first + s].data());
    }
  }
  return out;
}

}  // namespace facexfer::kernels
